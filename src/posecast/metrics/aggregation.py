"""Table values from per-frame metrics: sums "until t" and the PCK area under the curve."""

from __future__ import annotations

import numpy as np

__all__ = ["until", "auc", "auc_threshold_count"]


def auc_threshold_count(t: int) -> int:
    """How many PCK thresholds the AUC uses until frame ``t`` (fewer for short horizons, against saturation)."""
    # protocol: SPEC §4 — k = 6 for t < 6, 7 for t < 12, 8 for t < 18, 9 otherwise.
    if t < 6:
        return 6
    if t < 12:
        return 7
    if t < 18:
        return 8
    return 9


def auc(pck_values, thresholds, t: int) -> float:
    """Trapezoid area under PCK(ρ) over the first k thresholds, divided by ρ_k − ρ_1."""
    k = auc_threshold_count(t)
    rho = np.asarray(thresholds[:k], dtype=np.float64)
    values = np.asarray(pck_values[:k], dtype=np.float64)
    area = float(np.sum((values[1:] + values[:-1]) * np.diff(rho)) / 2)
    return area / float(rho[-1] - rho[0])


def until(per_frame: dict, t: int, thresholds) -> dict:
    """Table values until frame ``t`` (1-based, inclusive) from per-frame means over samples.

    ``per_frame`` holds ``euler``, ``joint_angle``, ``positional`` arrays (T,) and ``pck`` (T, R).
    Euler, joint angle and positional are **sums** over frames 1..t; PCK is the mean over those
    frames, summarised as the AUC (SPEC §4).
    """
    if t > len(per_frame["joint_angle"]):
        raise ValueError(f"horizon {t} is beyond the {len(per_frame['joint_angle'])} scored frames")
    # protocol: SPEC §4 — "until t" is a sum of per-frame values, not a mean.
    row = {
        name: float(np.sum(np.asarray(per_frame[name][:t], dtype=np.float64)))
        for name in ("euler", "joint_angle", "positional")
    }
    pck_until = np.asarray(per_frame["pck"][:t], dtype=np.float64).mean(0)
    row["auc"] = auc(pck_until, thresholds, t)
    return row
