"""Learning-rate and teacher-forcing schedules: pure functions of the step or the epoch.

A schedule keeps no state of its own, so resuming a run only needs the step and the epoch.
"""

from __future__ import annotations

import math

__all__ = ["DECAY_MODES", "staircase", "per_epoch", "learning_rate"]

DECAY_MODES = ("staircase", "epoch", "none")


def staircase(step: int, *, base: float, rate: float, every: int) -> float:
    """``base · rate^floor(step / every)``, the exponential staircase decay of SPEC §6."""
    if every <= 0:
        raise ValueError(f"staircase decay needs every > 0, got {every}")
    return base * rate ** math.floor(step / every)


def per_epoch(epoch: int, *, base: float, rate: float) -> float:
    """``base · rate^epoch``: QuaterNet's decay once an epoch (learning rate and teacher forcing)."""
    return base * rate**epoch


def learning_rate(step: int, epoch: int, *, base: float, mode: str, rate: float, every: int) -> float:
    """The learning rate at ``step`` (counted from 0) within ``epoch`` for a decay ``mode``."""
    if mode == "staircase":
        return staircase(step, base=base, rate=rate, every=every)
    if mode == "epoch":
        return per_epoch(epoch, base=base, rate=rate)
    if mode == "none":
        return base
    raise ValueError(f"unknown learning-rate decay {mode!r}; expected one of {list(DECAY_MODES)}")
