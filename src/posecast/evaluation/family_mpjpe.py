"""The ``mpjpe`` metric family (docs/protocols/mpjpe.md): MPJPE of joint positions in mm, root position and rotation
removed, one row per action and their average. The registry imports this module on its first read.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import torch

from posecast.data.features import expmap_positions_mm
from posecast.evaluation.families import FamilyView, MetricFamily, Table, register_family
from posecast.evaluation.protocols import Protocol
from posecast.evaluation.report import mpjpe_comparison
from posecast.evaluation.resolve import family_of
from posecast.evaluation.samples import ProtocolSamples
from posecast.evaluation.scoring import score_positions, to_positions
from posecast.evaluation.tables import mpjpe_rows
from posecast.metrics import complete_positions
from posecast.metrics.entries import Metric, metric_registry
from posecast.skeleton import Skeleton, get_skeleton

if TYPE_CHECKING:  # the score path loads no model code
    from posecast.forecaster import Forecaster

__all__ = ["MPJPE", "MPJPE_METRICS"]


# protocol: docs/protocols/mpjpe.md#mpjpe — the headline MPJPE (over all joints, or the predicted ones where
# the protocol says so: Protocol.mpjpe_joints) and the MPJPE over the predicted joints, both computed by metrics.mpjpe.
#: the mpjpe family's metrics
MPJPE_METRICS = metric_registry(
    "mpjpe metric",
    Metric("mpjpe", "MPJPE", "mm", 1, "at", curve="MPJPE (mm)"),
    Metric("mpjpe{predicted}", "MPJPE of the predicted joints", "mm", 1, "at", tabled=False),
)


def _predict_positions(forecaster: Forecaster, samples: ProtocolSamples) -> torch.Tensor:
    seed = torch.from_numpy(np.asarray(samples.seed, dtype=np.float32))  # a view: the forecaster reads it in batches
    # (N, T, P, 3), the predicted joints alone: scoring and the viewer complete them from the truth
    # (complete_positions), so the model's own completion of every joint would be thrown away
    return forecaster.predict_positions(seed, samples.target.shape[1], joints="predicted")  # mpjpe scores in float64


def _score_position_windows(pred: torch.Tensor, samples: ProtocolSamples) -> dict:
    skeleton = samples.scoring_skeleton()
    # protocol: docs/protocols/mpjpe.md#positions — ground truth by FK of every joint in mm, root position and
    # rotation removed.
    target = expmap_positions_mm(samples.target, skeleton)
    return score_positions(pred, target, protocol=samples.protocol, skeleton=skeleton, actions=samples.actions)


def _parse_positions(x, *, skeleton: Skeleton, rep: str | None, name: str) -> torch.Tensor:
    return to_positions(x, skeleton=skeleton, name=name)  # positions have no representation to choose


def _positions_mm(expmap: np.ndarray, skeleton: Skeleton) -> np.ndarray:
    """Positions in mm as the MPJPE protocols score them (docs/protocols/mpjpe.md#positions)."""
    return expmap_positions_mm(expmap, skeleton).numpy()


def _score_positions(pred: torch.Tensor, target: torch.Tensor, *, seed=None, **where) -> dict:
    return score_positions(pred, target, **where)  # the seed plays no part in MPJPE


def _positions_view(pred: torch.Tensor, truth: np.ndarray, skeleton: Skeleton) -> np.ndarray:
    # drawn as scored: the truth's unpredicted joints, the twins copied (docs/protocols/mpjpe.md#mpjpe)
    return complete_positions(pred, torch.from_numpy(truth), skeleton).numpy()


def _mpjpe_title(protocol: Protocol) -> str:
    skeleton = get_skeleton(protocol.skeleton)
    unit = family_of(protocol).unit
    if protocol.mpjpe_joints == "predicted":
        return f"MPJPE ({unit}, the {len(skeleton.position_joints)} predicted joints) per action"
    return f"MPJPE ({unit}, all {skeleton.num_joints} joints) per action"


# protocol: docs/protocols/mpjpe.md#mpjpe — MPJPE of joint positions in mm, one row per action and their average.
MPJPE = register_family(
    MetricFamily(
        name="mpjpe",
        description="MPJPE of joint positions in mm, root position and rotation removed (see docs/protocols/mpjpe.md)",
        representation="xyz",
        unit="mm",
        metrics=MPJPE_METRICS,
        predict=_predict_positions,
        score_windows=_score_position_windows,
        parse=_parse_positions,
        score=_score_positions,
        tables={"mpjpe": Table(rows=mpjpe_rows, title=_mpjpe_title, compare=mpjpe_comparison, report_layouts=("3d",))},
        criteria={"mpjpe_mean": lambda per_frame: float(np.mean(per_frame["mpjpe"]))},
        result_keys=("average",),
        windows=lambda expmap, skeleton: _positions_mm(expmap, skeleton).astype(np.float32),
        view=FamilyView(
            truth=_positions_mm,
            prediction=_positions_view,
            units="mm",
            metric="MPJPE: joint distance in mm, root position and rotation removed",
            error_joints=lambda skeleton: tuple(skeleton.position_joints),
        ),
    )
)
