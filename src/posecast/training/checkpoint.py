"""The random-number states a bit-exact resume needs, as plain data for a checkpoint.

A checkpoint is a plain dict of tensors, numbers, strings, lists and dicts, written by
``posecast.fileio.save_torch_file`` and read by ``load_torch_file`` (``weights_only``): nothing in it can run code.
"""

from __future__ import annotations

import random

import numpy as np
import torch

__all__ = ["capture_rng_state", "restore_rng_state"]


def capture_rng_state() -> dict:
    """The global generators of Python, NumPy and torch (CPU and every CUDA device), as plain data."""
    kind, keys, pos, has_gauss, cached = np.random.get_state()
    state = {
        "python": _to_plain(random.getstate()),
        "numpy": {
            "kind": kind,
            "keys": torch.from_numpy(keys.astype(np.int64)),
            "pos": int(pos),
            "has_gauss": int(has_gauss),
            "cached_gaussian": float(cached),
        },
        "torch": torch.get_rng_state(),
    }
    if torch.cuda.is_available():
        state["cuda"] = torch.cuda.get_rng_state_all()
    return state


def restore_rng_state(state: dict) -> None:
    """Undo :func:`capture_rng_state`: every generator continues where the saved run stood."""
    version, internal, gauss = state["python"]
    random.setstate((version, tuple(internal), gauss))
    n = state["numpy"]
    np.random.set_state(
        (n["kind"], n["keys"].numpy().astype(np.uint32), n["pos"], n["has_gauss"], n["cached_gaussian"])
    )
    torch.set_rng_state(state["torch"])
    if "cuda" in state and torch.cuda.is_available():
        torch.cuda.set_rng_state_all(state["cuda"])


def _to_plain(value):
    """Tuples to lists, recursively (Python's random state is nested tuples of ints)."""
    if isinstance(value, tuple):
        return [_to_plain(v) for v in value]
    return value
