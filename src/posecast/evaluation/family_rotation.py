"""The ``rotation`` metric family (docs/protocols/rotation.md): Euler, joint-angle, positional error and PCK of
local rotations, with the "until t" tables of AMASS (the SPL paper's Tables 5, 7) and the per-action Euler table of
H3.6M and CMU.

Its metrics are :data:`posecast.metrics.entries.ROTATION_METRICS`; the registry imports this module on its
first read.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import torch

from posecast.errors import InputError
from posecast.evaluation.families import FamilyView, MetricFamily, Table, register_family
from posecast.evaluation.protocols import PROTOCOLS
from posecast.evaluation.report import PER_ACTION_LEGEND, UNTIL_LEGEND, per_action_comparison, until_comparison
from posecast.evaluation.resolve import family_of
from posecast.evaluation.samples import ProtocolSamples
from posecast.evaluation.scoring import parse_rotations, score_rotations
from posecast.evaluation.tables import per_action_rows, until_rows
from posecast.metrics.entries import ROTATION_METRICS
from posecast.rotations import expmap_to_rotmat, project_to_rotation
from posecast.skeleton import Skeleton
from posecast.viz.view import POSITIONAL_METRIC, positions_of

if TYPE_CHECKING:  # the score path loads no model code
    from posecast.forecaster import Forecaster

__all__ = ["ROTATION"]


def _seed(samples: ProtocolSamples) -> torch.Tensor:
    return torch.from_numpy(np.asarray(samples.seed, dtype=np.float32))  # a view: the forecaster reads it in batches


def _rotmat(expmap: np.ndarray) -> torch.Tensor:
    return expmap_to_rotmat(torch.as_tensor(expmap, dtype=torch.float64))


def _predict_rotations(forecaster: Forecaster, samples: ProtocolSamples) -> torch.Tensor:
    if forecaster.rep == "xyz":
        positions = [p for p in PROTOCOLS.values() if family_of(p).representation == "xyz"]
        raise InputError(
            f"a positions (xyz) model cannot be scored with the rotation protocol {samples.protocol.name}; "
            f"use a positions protocol ({', '.join(p.name for p in positions)})"
        )
    return forecaster.predict(_seed(samples), samples.target.shape[1]).to(torch.float64)


def _score_rotation_windows(pred: torch.Tensor, samples: ProtocolSamples) -> dict:
    skeleton = samples.scoring_skeleton()
    return score_rotations(
        pred,
        _rotmat(samples.target[..., list(skeleton.major_joints), :]),
        protocol=samples.protocol,
        skeleton=skeleton,
        actions=samples.actions,
        seed=_rotmat(samples.seed),
    )


def _modelled_positions(expmap: np.ndarray, skeleton: Skeleton) -> np.ndarray:
    """Positions of the joints the models predict in thigh units; the others (SMPL: the root) at rest."""
    return positions_of(skeleton.full_from_major(_rotmat(expmap[..., list(skeleton.major_joints), :])), skeleton)


def _expmap_rows(expmap: np.ndarray, skeleton: Skeleton) -> np.ndarray:
    """Exp-map rows (N, T, K·3) of the major joints: what the rotation metrics score
    (docs/protocols/rotation.md#the-metrics)."""
    major = np.ascontiguousarray(expmap[..., list(skeleton.major_joints), :], dtype=np.float32)
    return major.reshape(*major.shape[:-2], -1)


def _rotation_view(pred: torch.Tensor, truth: np.ndarray, skeleton: Skeleton) -> np.ndarray:
    # projected as the metrics project it (docs/protocols/rotation.md#the-metrics): raw matrices need not be rotations
    return positions_of(skeleton.full_from_major(project_to_rotation(pred)), skeleton)


_UNTIL = Table(
    rows=until_rows,
    title=lambda protocol: "values until t (sums; PCK as AUC)",
    compare=until_comparison,
    report_layouts=("short", "long"),
    legend=UNTIL_LEGEND,
)
# the per-action table shows Martinez's per-window Euler error alone (``srnn_euler``), no other metric
_PER_ACTION = Table(
    rows=per_action_rows,
    title=lambda protocol: "per-frame Euler error (rad) per action",
    compare=per_action_comparison,
    report_layouts=("h36m",),
    legend=PER_ACTION_LEGEND,
    metric_legends=False,
)

# protocol: docs/protocols/rotation.md — the rotation metrics and their tables, scored on local rotations.
ROTATION = register_family(
    MetricFamily(
        name="rotation",
        description="Euler, joint-angle, positional error and PCK of local rotations (see docs/protocols/rotation.md)",
        representation="rotmat",
        unit="rad",
        metrics=ROTATION_METRICS,
        predict=_predict_rotations,
        score_windows=_score_rotation_windows,
        parse=parse_rotations,
        score=score_rotations,
        tables={"until": _UNTIL, "per_action": _PER_ACTION},
        criteria={
            # protocol: docs/protocols/rotation.md#amass-spl — AMASS validates on the joint-angle sum over the
            # target frames
            "joint_angle_sum": lambda per_frame: float(np.sum(per_frame["joint_angle"])),
            "euler_mean": lambda per_frame: float(np.mean(per_frame["euler"])),
        },
        result_keys=("until",),
        pck=True,
        windows=_expmap_rows,
        view=FamilyView(
            truth=_modelled_positions, prediction=_rotation_view, units="thigh units", metric=POSITIONAL_METRIC
        ),
    )
)
