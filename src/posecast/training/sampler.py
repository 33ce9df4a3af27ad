"""Seeded random training windows whose position in the stream can be saved and restored."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

__all__ = ["WindowSampler", "WINDOW_MODES"]

WINDOW_MODES = ("per-sequence", "uniform", "all", "independent")


class WindowSampler:
    """Draw batches of ``(sequence index, start frame)`` for windows of ``window`` frames.

    ``mode="per-sequence"`` walks through shuffled passes over the sequences and cuts one random
    window from each (SPL's input pipeline, so one pass is one epoch); ``mode="uniform"`` draws
    every window uniformly from all valid start frames of all sequences; ``mode="all"`` takes every
    window (stride 1) once a pass, in an order shuffled anew each pass, and drops a pass's last
    incomplete batch (siMLPe's ``DataLoader(shuffle=True, drop_last=True)``; a pass is an epoch);
    ``mode="independent"`` draws each window on its own, in three uniform draws: a subject (``groups``,
    one label a sequence; None: every sequence its own), one of that subject's sequences, and a start in
    ``[0, L − window)`` — the upper bound exclusive, so a sequence's last window is never drawn and a
    sequence of exactly ``window`` frames none (DLow's ``Dataset.sample``, which HumanMAC copies).
    Sequences shorter than ``window`` are left out. The whole stream follows one NumPy generator
    seeded with ``seed`` (the ``"all"`` permutations one generator a pass, from ``(seed, pass)``, so
    the state stays small), so :meth:`state_dict` / :meth:`load_state_dict` continue it exactly.

    ``time_reversal``: the probability :meth:`draw_reversed` marks a window to be reversed in time.
    """

    def __init__(
        self,
        lengths: Sequence[int],
        *,
        window: int,
        batch_size: int,
        seed: int,
        mode: str = "per-sequence",
        time_reversal: float = 0.0,
        groups: Sequence | None = None,
    ):
        if mode not in WINDOW_MODES:
            raise ValueError(f"unknown window mode {mode!r}; expected one of {list(WINDOW_MODES)}")
        lengths = np.asarray(lengths, dtype=np.int64)
        # protocol: docs/models/dlow.md — DLow draws starts randint(L − window): the last window never, L = window none
        exclusive = mode == "independent"
        self.ids = np.flatnonzero(lengths > window if exclusive else lengths >= window)
        if len(self.ids) == 0:
            more = "more than " if exclusive else ""
            raise ValueError(f"no training sequence has the {more}{window} frames a window needs")
        self.room = lengths[self.ids] - window + (0 if exclusive else 1)  # valid start frames per kept sequence
        self.window, self.batch_size, self.mode = window, batch_size, mode
        self.seed, self.time_reversal = seed, float(time_reversal)
        self.rng = np.random.Generator(np.random.PCG64(seed))
        self._order = np.empty(0, dtype=np.int64)
        self._cursor = 0
        self._pass = -1  # "all": the pass whose permutation ``_order`` holds
        self._cumulative = np.cumsum(self.room)  # windows before and in each kept sequence
        # "independent": the kept sequences grouped by subject, each group's positions in self.ids
        labels = np.arange(len(lengths)) if groups is None else np.asarray(groups, dtype=object)
        if len(labels) != len(lengths):
            raise ValueError(f"{len(labels)} groups for {len(lengths)} sequences")
        _, group = np.unique(labels[self.ids].astype(str), return_inverse=True)
        self._members = np.argsort(group, kind="stable")  # kept positions, group by group
        self._group_size = np.bincount(group)
        self._group_first = np.cumsum(self._group_size) - self._group_size

    @property
    def num_sequences(self) -> int:
        return len(self.ids)

    def steps_per_epoch(self) -> int:
        """Batches in one pass over the kept sequences (at least 1); the trainer's epoch.

        Batches run on across passes, so with ``ceil`` an epoch is up to one batch more than a
        pass. In ``"uniform"`` mode it is the same number of batches (as many windows as sequences);
        in ``"all"`` mode the full batches of one pass over every window.
        """
        if self.mode == "all":
            return max(1, int(self._cumulative[-1]) // self.batch_size)
        return max(1, -(-len(self.ids) // self.batch_size))

    def next_batch(self) -> tuple[np.ndarray, np.ndarray]:
        """``(sequence ids (B,), start frames (B,))`` of the next batch."""
        if self.mode == "independent":
            return self._independent(self.batch_size)
        if self.mode in ("uniform", "all"):
            cumulative = self._cumulative
            if self.mode == "uniform":
                flat = self.rng.integers(0, cumulative[-1], size=self.batch_size)
            else:
                flat = self._take_all(self.batch_size)
            pick = np.searchsorted(cumulative, flat, side="right")
            starts = flat - (cumulative[pick] - self.room[pick])
        else:
            pick = self._take(self.batch_size)
            starts = (self.rng.random(self.batch_size) * self.room[pick]).astype(np.int64)
        return self.ids[pick], starts

    def _independent(self, n: int) -> tuple[np.ndarray, np.ndarray]:
        """``n`` windows, each a uniform group, a uniform sequence of it, a uniform start (three draws a batch)."""
        group = self.rng.integers(0, len(self._group_size), size=n)  # (n,)
        within = self.rng.integers(0, self._group_size[group])  # (n,) a sequence of each window's group
        pick = self._members[self._group_first[group] + within]  # positions in self.ids
        starts = self.rng.integers(0, self.room[pick])  # (n,) in [0, L − window)
        return self.ids[pick], starts

    def draw_reversed(self, n: int) -> np.ndarray:
        """``(n,)`` bools: which windows of a batch to reverse in time (no draw when the probability is 0)."""
        if self.time_reversal <= 0.0:
            return np.zeros(n, dtype=bool)
        return self.rng.random(n) < self.time_reversal

    def _take_all(self, n: int) -> np.ndarray:
        """The next ``n`` flat window indices of the shuffled passes over every window."""
        total = int(self._cumulative[-1])
        drop_last = total >= n  # a pass with fewer windows than a batch runs on into the next
        out = []
        while n > 0:
            left = len(self._order) - self._cursor
            if left <= 0 or (drop_last and left < n and not out):
                self._new_pass()
            chunk = self._order[self._cursor : self._cursor + n]
            self._cursor += len(chunk)
            n -= len(chunk)
            out.append(chunk)
        return np.concatenate(out)

    def _new_pass(self, index: int | None = None) -> None:
        self._pass = self._pass + 1 if index is None else index
        order_rng = np.random.Generator(np.random.PCG64([self.seed, self._pass]))
        self._order, self._cursor = order_rng.permutation(int(self._cumulative[-1])), 0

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
        order = [] if self.mode == "all" else self._order.tolist()  # "all": rebuilt from (seed, pass)
        return {
            "rng": self.rng.bit_generator.state,
            "order": order,
            "cursor": self._cursor,
            "pass": self._pass,
            "order_seed": self.seed,
        }

    def load_state_dict(self, state: dict) -> None:
        self.rng.bit_generator.state = state["rng"]
        if self.mode == "all":
            self.seed, self._pass = int(state.get("order_seed", self.seed)), int(state.get("pass", -1))
            if self._pass >= 0:
                self._new_pass(self._pass)
            else:
                self._order = np.empty(0, dtype=np.int64)
        else:
            self._order = np.asarray(state["order"], dtype=np.int64)
        self._cursor = int(state["cursor"])
