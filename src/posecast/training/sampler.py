"""Seeded random training windows whose position in the stream can be saved and restored."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

__all__ = ["WindowSampler", "WINDOW_MODES"]

WINDOW_MODES = ("per-sequence", "uniform")


class WindowSampler:
    """Draw batches of ``(sequence index, start frame)`` for windows of ``window`` frames.

    ``mode="per-sequence"`` walks through shuffled passes over the sequences and cuts one random
    window from each (SPL's input pipeline, so one pass is one epoch); ``mode="uniform"`` draws
    every window uniformly from all valid start frames of all sequences. Sequences shorter than
    ``window`` are left out. The whole stream follows one NumPy generator seeded with ``seed``,
    so :meth:`state_dict` / :meth:`load_state_dict` continue it exactly.
    """

    def __init__(self, lengths: Sequence[int], *, window: int, batch_size: int, seed: int, mode: str = "per-sequence"):
        if mode not in WINDOW_MODES:
            raise ValueError(f"unknown window mode {mode!r}; expected one of {list(WINDOW_MODES)}")
        lengths = np.asarray(lengths, dtype=np.int64)
        self.ids = np.flatnonzero(lengths >= window)
        if len(self.ids) == 0:
            raise ValueError(f"no training sequence has the {window} frames a window needs")
        self.room = lengths[self.ids] - window + 1  # valid start frames per kept sequence
        self.window, self.batch_size, self.mode = window, batch_size, mode
        self.rng = np.random.Generator(np.random.PCG64(seed))
        self._order = np.empty(0, dtype=np.int64)
        self._cursor = 0

    @property
    def num_sequences(self) -> int:
        return len(self.ids)

    def steps_per_epoch(self) -> int:
        """Batches in one pass over the kept sequences (at least 1); the trainer's epoch.

        Batches run on across passes, so with ``ceil`` an epoch is up to one batch more than a
        pass. In ``"uniform"`` mode it is the same number of batches (as many windows as sequences).
        """
        return max(1, -(-len(self.ids) // self.batch_size))

    def next_batch(self) -> tuple[np.ndarray, np.ndarray]:
        """``(sequence ids (B,), start frames (B,))`` of the next batch."""
        if self.mode == "uniform":
            cumulative = np.cumsum(self.room)
            flat = self.rng.integers(0, cumulative[-1], size=self.batch_size)
            pick = np.searchsorted(cumulative, flat, side="right")
            starts = flat - (cumulative[pick] - self.room[pick])
        else:
            pick = self._take(self.batch_size)
            starts = (self.rng.random(self.batch_size) * self.room[pick]).astype(np.int64)
        return self.ids[pick], starts

    def _take(self, n: int) -> np.ndarray:
        """The next ``n`` positions of the shuffled-pass stream (a new pass when one runs out)."""
        out = []
        while n > 0:
            if self._cursor >= len(self._order):
                self._order, self._cursor = self.rng.permutation(len(self.ids)), 0
            chunk = self._order[self._cursor : self._cursor + n]
            self._cursor += len(chunk)
            n -= len(chunk)
            out.append(chunk)
        return np.concatenate(out)

    def state_dict(self) -> dict:
        return {"rng": self.rng.bit_generator.state, "order": self._order.tolist(), "cursor": self._cursor}

    def load_state_dict(self, state: dict) -> None:
        self.rng.bit_generator.state = state["rng"]
        self._order = np.asarray(state["order"], dtype=np.int64)
        self._cursor = int(state["cursor"])
