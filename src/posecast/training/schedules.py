"""Learning-rate and teacher-forcing schedules: pure functions of the step or the epoch.

A schedule keeps no state of its own, so resuming a run only needs the step and the epoch.
"""

from __future__ import annotations

import bisect
import math
from collections.abc import Sequence

__all__ = ["DECAY_MODES", "staircase", "per_epoch", "piecewise", "learning_rate"]

DECAY_MODES = ("staircase", "epoch", "piecewise", "none")


def staircase(step: int, *, base: float, rate: float, every: int) -> float:
    """``base · rate^floor(step / every)``, SPL's exponential staircase decay (docs/models/spl.md#training-recipe)."""
    if every <= 0:
        raise ValueError(f"staircase decay needs every > 0, got {every}")
    return base * rate ** math.floor(step / every)


def per_epoch(epoch: int, *, base: float, rate: float) -> float:
    """``base · rate^epoch``: QuaterNet's decay once an epoch (learning rate and teacher forcing)."""
    return base * rate**epoch


def piecewise(step: int, *, base: float, milestones: Sequence[int], values: Sequence[float]) -> float:
    """``base`` before ``milestones[0]``, then ``values[i]`` from step ``milestones[i]`` on (iteration-based).

    siMLPe on H3.6M (docs/models/simlpe.md#presets): ``base=3e-4, milestones=[30000], values=[1e-5]``.
    """
    if len(milestones) != len(values):
        raise ValueError(f"piecewise decay needs one value per milestone, got {len(milestones)} and {len(values)}")
    piece = bisect.bisect_right(list(milestones), step)  # milestones passed so far
    return base if piece == 0 else float(values[piece - 1])


def learning_rate(
    step: int,
    epoch: int,
    *,
    base: float,
    mode: str,
    rate: float,
    every: int,
    milestones: Sequence[int] = (),
    values: Sequence[float] = (),
) -> float:
    """The learning rate at ``step`` (counted from 0) within ``epoch`` for a decay ``mode``."""
    if mode == "piecewise":
        return piecewise(step, base=base, milestones=milestones, values=values)
    if mode == "staircase":
        return staircase(step, base=base, rate=rate, every=every)
    if mode == "epoch":
        return per_epoch(epoch, base=base, rate=rate)
    if mode == "none":
        return base
    raise ValueError(f"unknown learning-rate decay {mode!r}; expected one of {list(DECAY_MODES)}")
