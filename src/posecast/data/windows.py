"""Evaluation and training windows as index arrays ``(seq_ids, starts)``; no data is touched.

Every function takes the sequence lengths (frames, at the protocol rate) and returns int64
arrays; ``MotionStore.gather(seq_ids, starts, length)`` turns them into poses.
"""

from __future__ import annotations

import hashlib

import numpy as np

from posecast.errors import InputError

__all__ = [
    "AMASS_WINDOW",
    "AMASS_STRIDE",
    "AMASS_VALIDATION_WINDOW",
    "SRNN_SEED",
    "SRNN_SEED_FRAMES",
    "SRNN_TARGET_FRAMES",
    "amass_test_windows",
    "amass_validation_windows",
    "random_windows",
    "srnn_windows",
    "cmu_windows",
    "dlow_windows",
    "window_list_sha256",
]

AMASS_WINDOW = 180  # protocol: docs/protocols/rotation.md#amass-spl — 120 seed + up to 60 target frames at 60 fps
AMASS_STRIDE = 120
AMASS_VALIDATION_WINDOW = 144  # 120 seed + 24 target
SRNN_SEED = 1234567890  # protocol: docs/protocols/rotation.md#h36m-srnn — Martinez's find_indices_srnn
SRNN_SEED_FRAMES = 50
SRNN_TARGET_FRAMES = 25
_SRNN_MARGIN = 150  # Martinez: prefix 50 + suffix 100 frames kept clear at the end
_SRNN_FIRST = 16


def _lengths(lengths) -> np.ndarray:
    out = np.asarray(lengths, dtype=np.int64)
    if out.ndim != 1:
        raise ValueError(f"lengths must be 1-D, got shape {out.shape}")
    return out


def amass_test_windows(
    lengths, *, window: int = AMASS_WINDOW, stride: int = AMASS_STRIDE
) -> tuple[np.ndarray, np.ndarray]:
    """All windows ``[s, s + window)`` with ``s = 0, stride, 2·stride, …`` inside each sequence.

    Returns ``(seq_ids, starts)`` (N,) int64, sequence-major. A sequence of length L gives
    ``max((L − window) // stride + 1, 0)`` windows.
    """
    # protocol: docs/protocols/rotation.md#amass-spl — test sequences cut into 180-frame windows with stride 120.
    lengths = _lengths(lengths)
    counts = np.where(lengths >= window, (lengths - window) // stride + 1, 0)
    seq_ids = np.repeat(np.arange(len(lengths), dtype=np.int64), counts)
    first = np.cumsum(counts) - counts  # flat index of each sequence's first window
    starts = (np.arange(counts.sum(), dtype=np.int64) - np.repeat(first, counts)) * stride
    return seq_ids, starts


def amass_validation_windows(lengths, *, window: int = AMASS_VALIDATION_WINDOW) -> tuple[np.ndarray, np.ndarray]:
    """One window per sequence, centred: start ``max(L // 2 − window // 2, 0)`` (72 for 144).

    Sequences shorter than ``window`` cannot hold one and are left out.
    """
    # protocol: docs/protocols/rotation.md#amass-spl — validation: one window per sequence, starting at
    # max(L//2 − 72, 0).
    lengths = _lengths(lengths)
    keep = np.flatnonzero(lengths >= window)
    starts = np.maximum(lengths[keep] // 2 - window // 2, 0)
    return keep.astype(np.int64), starts.astype(np.int64)


def random_windows(lengths, window: int, n: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """``n`` training windows drawn uniformly over all valid (sequence, start) pairs.

    A sequence of length L has ``L − window + 1`` valid starts, so longer sequences are drawn
    proportionally more often and every window position is equally likely.
    """
    lengths = _lengths(lengths)
    valid = np.maximum(lengths - window + 1, 0)
    total = int(valid.sum())
    if total == 0:
        raise ValueError(f"no sequence holds a window of {window} frames (longest is {lengths.max(initial=0)})")
    flat = rng.integers(0, total, size=n)
    ends = np.cumsum(valid)
    seq_ids = np.searchsorted(ends, flat, side="right")
    starts = flat - (ends[seq_ids] - valid[seq_ids])
    return seq_ids.astype(np.int64), starts.astype(np.int64)


def srnn_windows(T1: int, T2: int, *, rounds: int = 4) -> tuple[np.ndarray, np.ndarray]:
    """Martinez's SRNN test draws for one action: ``(subactions, starts)`` of 2·rounds windows.

    ``T1``, ``T2``: 25 fps lengths of subactions 1 and 2 (``ceil(frames_50fps / 2)``). The window
    is ``x25[start : start + 75]``: 50 seed then 25 target frames. ``rounds=4`` is the 8-sample
    protocol, ``rounds=128`` the 256-sample sampler (the same draws continued).
    """
    # protocol: docs/protocols/rotation.md#h36m-srnn — a fresh RandomState(1234567890) per action; each round draws
    # randint(16, T1 − 150) for subaction 1 and then randint(16, T2 − 150) for subaction 2.
    # The draws are sequential by nature (one RNG stream), a loop over 2·rounds scalars.
    for sub, length in ((1, T1), (2, T2)):
        if length - _SRNN_MARGIN <= _SRNN_FIRST:
            raise InputError(
                f"subaction {sub} has {length} frames at 25 fps; "
                f"the SRNN windows need more than {_SRNN_FIRST + _SRNN_MARGIN}"
            )
    rng = np.random.RandomState(SRNN_SEED)
    starts = np.empty(2 * rounds, dtype=np.int64)
    for i in range(rounds):
        starts[2 * i] = rng.randint(_SRNN_FIRST, T1 - _SRNN_MARGIN)
        starts[2 * i + 1] = rng.randint(_SRNN_FIRST, T2 - _SRNN_MARGIN)
    subactions = np.tile(np.array([1, 2], dtype=np.int64), rounds)
    return subactions, starts


_CMU_WINDOW = 75  # protocol: docs/protocols/rotation.md#cmu-euler-8 — 50 seed + 25 target frames after each draw


def cmu_windows(length: int, *, draws: int = 8, name: str = "sequence") -> np.ndarray:
    """Li et al.'s / LTD's CMU test draws for one file of ``length`` frames (60 Hz): (draws,) starts.

    The window is ``x[start : start + 75]``: 50 seed then 25 target frames.
    """
    # protocol: docs/protocols/rotation.md#cmu-euler-8 — a fresh RandomState(1234567890) per test file; it draws
    # randint(0, N − 75).
    if length <= _CMU_WINDOW:
        raise InputError(f"{name} has {length} frames at 60 Hz; the CMU windows need more than {_CMU_WINDOW}")
    rng = np.random.RandomState(SRNN_SEED)
    return np.array([rng.randint(0, length - _CMU_WINDOW) for _ in range(draws)], dtype=np.int64)


def dlow_windows(lengths, *, history: int, future: int) -> tuple[np.ndarray, np.ndarray]:
    """DLow's test windows: starts ``range(0, L − (history + future), history)`` in each sequence of length L.

    The upper bound is exclusive (a window ending on the last frame is not used, a sequence of exactly
    ``history + future`` frames has none). Returns ``(seq_ids, starts)`` (N,) int64, sequence-major and each
    sequence's starts ascending: the order that numbers the windows of the stochastic protocols.
    """
    # protocol: docs/protocols/stochastic.md — DLow's iter_generator(step=t_his), copied by GSPS and STARS
    if history < 1 or future < 0:
        raise ValueError(f"history must be positive and future non-negative, got {history} and {future}")
    lengths = _lengths(lengths)
    room = lengths - (history + future)  # starts lie in [0, room)
    counts = np.where(room > 0, (room - 1) // history + 1, 0)
    seq_ids = np.repeat(np.arange(len(lengths), dtype=np.int64), counts)
    first = np.cumsum(counts) - counts
    starts = (np.arange(counts.sum(), dtype=np.int64) - np.repeat(first, counts)) * history
    return seq_ids, starts


def window_list_sha256(subjects, sequences, starts) -> str:
    """The sha256 of one line ``f"{subject},{sequence},{start}\n"`` per window, in window order, UTF-8: the
    fingerprint of a stochastic protocol's window set (HumanEva-I's 188 test windows: ``431785f4…46fc1``)."""
    # protocol: docs/protocols/stochastic.md#windows — the benchmark's fingerprint of its window list
    lines = (f"{subject},{sequence},{int(start)}\n" for subject, sequence, start in zip(subjects, sequences, starts))
    return hashlib.sha256("".join(lines).encode()).hexdigest()
