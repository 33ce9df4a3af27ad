"""Learning-rate and teacher-forcing schedules: pure functions of the step or the epoch.

A schedule keeps no state of its own, so resuming a run only needs the step and the epoch.
"""

from __future__ import annotations

import bisect
import math
from collections.abc import Sequence

__all__ = ["DECAY_MODES", "staircase", "per_epoch", "piecewise", "linear_after", "learning_rate"]

DECAY_MODES = ("staircase", "epoch", "piecewise", "linear", "none")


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


def linear_after(epoch: int, *, base: float, constant: int, epochs: int) -> float:
    """``base`` for the first ``constant`` epochs, then down in a straight line (DLow's schedule, both stages):

        base · (1 − max(0, e − constant) / (epochs − constant + 1))

    at epoch e (counted from 0), so the last epoch ``epochs − 1`` trains at ``base · 2 / (epochs − constant + 1)``
    (DLow: 100 of 500 epochs constant, factor 1 − max(0, e − 100)/401). Past ``epochs`` the rate stays at the
    value of epoch ``epochs`` rather than reaching zero and turning negative.
    """
    if epochs < 1 or not 0 <= constant <= epochs:
        raise ValueError(f"linear decay needs 0 <= constant <= epochs and epochs >= 1, got {constant} and {epochs}")
    return base * (1.0 - max(0, min(epoch, epochs) - constant) / (epochs - constant + 1))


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
    constant_epochs: int = 0,
    epochs: int = 0,
) -> float:
    """The learning rate at ``step`` (counted from 0) within ``epoch`` for a decay ``mode``."""
    if mode == "linear":
        return linear_after(epoch, base=base, constant=constant_epochs, epochs=epochs)
    if mode == "piecewise":
        return piecewise(step, base=base, milestones=milestones, values=values)
    if mode == "staircase":
        return staircase(step, base=base, rate=rate, every=every)
    if mode == "epoch":
        return per_epoch(epoch, base=base, rate=rate)
    if mode == "none":
        return base
    raise ValueError(f"unknown learning-rate decay {mode!r}; expected one of {list(DECAY_MODES)}")
