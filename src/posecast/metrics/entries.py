"""A metric is one entry: its key, label, unit, printed digits, how a table aggregates it, its legend.

A metric family (``posecast.evaluation.families``) holds its metrics in a :class:`~posecast.registry.Registry`,
in the order tables print them; the scoring, the "until t" aggregation, the tables, the report's legend and
columns and the error curves iterate that registry, so a metric added to a family (``family.metrics.add``)
is scored, printed, compared and drawn without another change. The rotation family's metrics live here,
beside the per-frame code that computes them (:mod:`posecast.metrics.per_frame` computes the built-in ones
in one pass; a metric of its own computes itself, ``Metric.per_frame``).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

from posecast.registry import Registry

if TYPE_CHECKING:
    from posecast.skeleton import Skeleton

__all__ = ["Metric", "AGGREGATIONS", "ROTATION_METRICS", "metric_registry"]

#: how a table turns per-frame values into one number at horizon t (``Metric.aggregation``):
#: ``sum``: the sum over frames 1..t ("until t", the rotation tables); ``auc``: the mean over frames 1..t of
#: per-threshold values, as the area under that curve (PCK); ``at``: the value of frame t (the MPJPE tables);
#: ``mean``: the mean over windows of one value a window, by an averaging rule (the stochastic tables).
AGGREGATIONS = ("sum", "auc", "at", "mean")


@dataclass(frozen=True)
class Metric:
    """One metric of a family.

    key: its name in a result's ``per_frame`` (and in its other tables); ``{predicted}`` in it stands for the
        number of the skeleton's position joints (``mpjpe{predicted}`` → ``mpjpe22`` on H3.6M): :meth:`key_for`.
    label, unit, digits: how tables name it and print it; legend: the report's line on how to read it
        (Markdown; empty: none).
    aggregation: one of :data:`AGGREGATIONS`; table_key: the name of its aggregated value where it differs
        from ``key`` (PCK's per-frame ``pck`` sums up as ``auc``).
    curve: the axis label of its error-versus-horizon curve (None: not drawn); tabled: printed in the
        family's tables (the MPJPE over the predicted joints is in the result only).
    per_frame(pred, target, skeleton) → (N, T): its per-window, per-frame values, for a metric the family's
        own per-frame pass does not compute (None: the family computes it). The inputs are what the family
        scores: local rotations (N, T, K or J, 3, 3), or positions in mm (N, T, P or J, 3).
    per_window(pred, target) → (n,): one value a window of K-sample predictions (n, K, T, D) against the true
        futures (n, T, D) (flat root-relative metres), for a metric of the stochastic family its kernel does not
        compute (None: the kernel computes it).
    """

    key: str
    label: str
    unit: str
    digits: int
    aggregation: str
    legend: str = ""
    curve: str | None = None
    tabled: bool = True
    table_key: str | None = None
    per_frame: Callable | None = None
    per_window: Callable | None = None

    def __post_init__(self):
        if self.aggregation not in AGGREGATIONS:
            raise ValueError(f"metric {self.key!r}: aggregation {self.aggregation!r}; expected one of {AGGREGATIONS}")

    @property
    def column(self) -> str:
        """The name of its aggregated value in a table (``until``): ``table_key`` or ``key``."""
        return self.table_key or self.key

    def key_for(self, skeleton: Skeleton) -> str:
        """``key`` for ``skeleton`` (``{predicted}`` replaced by its number of position joints)."""
        return self.key.format(predicted=len(skeleton.position_joints)) if "{" in self.key else self.key


def metric_registry(kind: str, *metrics: Metric) -> Registry[Metric]:
    """A family's metrics, in the order given (tables print them so), by key."""
    return Registry(kind, {metric.key: metric for metric in metrics})


# protocol: docs/protocols/rotation.md#the-metrics — the four metrics of the SPL evaluation, in the order of its
# Tables 5 and 7.
#: the rotation family's metrics (``posecast.evaluation.families.FAMILIES["rotation"].metrics``)
ROTATION_METRICS = metric_registry(
    "rotation metric",
    Metric(
        "euler",
        "Euler",
        "rad",
        2,
        "sum",
        legend="Martinez et al.'s Euler-angle error, radians: the L2 norm over every Euler angle of the "
        "local joint rotations whose ground truth varies.",
        curve="Euler angle error (rad)",
    ),
    Metric(
        "joint_angle",
        "Joint angle",
        "rad",
        3,
        "sum",
        legend="the angle of the rotation between predicted and true global joint rotations, radians, "
        "mean over the major joints.",
        curve="joint angle error (rad)",
    ),
    Metric(
        "positional",
        "Positional",
        "thigh units",
        3,
        "sum",
        legend="the distance between predicted and true joint positions after forward kinematics, in "
        "thigh units (one thigh bone long), mean over the major joints.",
        curve="positional error (thigh units)",
    ),
    Metric(
        "pck",
        "PCK (AUC)",
        "",
        2,
        "auc",
        legend="the share of joints closer than ρ to the truth, as the area under that curve over "
        "ρ = 0.001–0.3 thigh units, between 0 and 1; the mean (not a sum) over the frames; **higher is better**.",
        table_key="auc",
    ),
)
