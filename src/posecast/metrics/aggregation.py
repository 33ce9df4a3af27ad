"""Table values from per-frame metrics: sums "until t" and the PCK area under the curve."""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np

from posecast.metrics.entries import ROTATION_METRICS, Metric

__all__ = ["until", "auc", "auc_threshold_count"]


def auc_threshold_count(t: int) -> int:
    """How many PCK thresholds the AUC uses until frame ``t`` (fewer for short horizons, against saturation)."""
    # protocol: docs/protocols/rotation.md#tables-sums-until-t-and-the-auc — k = 6 for t < 6, 7 for t < 12,
    # 8 for t < 18, 9 otherwise.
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


def until(per_frame: dict, t: int, thresholds, *, metrics: Iterable[Metric] | None = None) -> dict:
    """Table values until frame ``t`` (1-based, inclusive) from per-frame means over samples: one value per
    metric (default: the rotation family's, ``ROTATION_METRICS``), under its ``Metric.column``.

    ``per_frame`` holds each metric's values under its key: (T,), or (T, R) per PCK threshold for ``auc``.
    A ``sum`` metric (Euler, joint angle, positional) is the **sum** over frames 1..t; an ``auc`` metric
    (PCK) the mean over those frames, summarised as the AUC
    (docs/protocols/rotation.md#tables-sums-until-t-and-the-auc).
    """
    metrics = list(ROTATION_METRICS.values() if metrics is None else metrics)
    frames = len(per_frame[metrics[0].key])
    if t > frames:
        raise ValueError(f"horizon {t} is beyond the {frames} scored frames")
    row = {}
    for metric in metrics:
        values = np.asarray(per_frame[metric.key][:t], dtype=np.float64)
        if metric.aggregation == "sum":
            # protocol: docs/protocols/rotation.md#tables-sums-until-t-and-the-auc — "until t" is a sum of
            # per-frame values, not a mean.
            row[metric.column] = float(np.sum(values))
        elif metric.aggregation == "auc":
            row[metric.column] = auc(values.mean(0), thresholds, t)
        else:
            raise ValueError(
                f"metric {metric.key!r}: an 'until t' table takes sums and AUCs, not {metric.aggregation!r}"
            )
    return row
