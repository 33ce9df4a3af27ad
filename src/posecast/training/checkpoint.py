"""Atomic checkpoint files and the random-number states a bit-exact resume needs.

A checkpoint is a plain dict of tensors, numbers, strings, lists and dicts, so it loads with
``torch.load(weights_only=True)``: nothing in it can run code.
"""

from __future__ import annotations

import io
import os
import random
from pathlib import Path

import numpy as np
import torch

from posecast.fileio import atomic_write_bytes, load_torch_file

__all__ = ["save_atomic", "load_checkpoint", "capture_rng_state", "restore_rng_state"]


def save_atomic(obj: dict, path: str | os.PathLike) -> Path:
    """``torch.save`` ``obj`` to ``path`` atomically: a reader sees the old file or the new one.

    The bytes go to a temporary file in the same folder, are flushed to disk and replace ``path``
    in one ``os.replace``; a failure on the way leaves ``path`` as it was.
    """
    buffer = io.BytesIO()
    torch.save(obj, buffer)
    atomic_write_bytes(path, buffer.getvalue())
    return Path(path)


def load_checkpoint(path: str | os.PathLike, *, format: str | None = None) -> dict:
    """Read a checkpoint onto the CPU (tensors only: no pickled code runs).

    A damaged or foreign file (or, given ``format``, one of another format) is an
    :class:`~posecast.errors.InputError` naming it.
    """
    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"{path}: no such checkpoint")
    return load_torch_file(path, what="checkpoint", format=format)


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
