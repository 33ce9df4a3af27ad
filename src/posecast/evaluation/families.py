"""Metric families: what a protocol predicts, how it scores and in which unit, its tables, its
validation criterion and what the viewer shows — one :class:`MetricFamily` entry each.

``Protocol.metric`` names a family and ``Protocol.family`` returns it; ``Protocol.layout`` picks one of
the family's :class:`Table` shapes and ``Protocol.validation`` one of its criteria. The runner, the
flat-array :func:`~posecast.evaluation.scoring.score`, the tables, reports, validation and the viewer
read these fields instead of testing the family's name. A new family is one :func:`register_family`
call (and its tests).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import torch

from posecast.data.features import expmap_positions_mm
from posecast.errors import InputError
from posecast.evaluation.protocols import PROTOCOLS, Protocol
from posecast.evaluation.report import (
    PER_ACTION_LEGEND,
    UNTIL_LEGEND,
    mpjpe_comparison,
    per_action_comparison,
    until_comparison,
)
from posecast.evaluation.samples import ProtocolSamples
from posecast.evaluation.scoring import parse_rotations, score_positions, score_rotations, to_positions
from posecast.evaluation.tables import mpjpe_rows, per_action_rows, until_rows
from posecast.metrics import complete_positions
from posecast.registry import Registry
from posecast.rotations import expmap_to_rotmat, project_to_rotation
from posecast.skeleton import Skeleton, get_skeleton
from posecast.viz.view import POSITIONAL_METRIC, positions_of

if TYPE_CHECKING:  # the score path loads no model code
    from posecast.forecaster import Forecaster

__all__ = ["MetricFamily", "Table", "FamilyView", "FAMILIES", "register_family", "ROTATION", "MPJPE"]


@dataclass(frozen=True)
class Table:
    """One table shape (``Protocol.layout``).

    rows(result, protocol): ``posecast score``'s (header, rows) of strings for one result.
    title(protocol): what the values are, for the heading of that table.
    compare(groups, horizons_ms, protocol, numbers): ``posecast report``'s (header, rows) over runs.
    report_layouts: the horizon sets (``posecast.evaluation.report.LAYOUTS``) a report prints by default.
    legend: Markdown lines on how to read the report's tables.
    """

    rows: Callable[[dict, Protocol], tuple[list[str], list[list[str]]]]
    title: Callable[[Protocol], str]
    compare: Callable[[dict, tuple[int, ...], Protocol, bool], tuple[list[str], list[list]]]
    report_layouts: tuple[str, ...]
    legend: tuple[str, ...] = ()


@dataclass(frozen=True)
class FamilyView:
    """What ``posecast view`` shows for the family: every track as joint positions (N, T, J, 3).

    truth(exp-maps (N, T, J, 3), skeleton): the data's seed or target as positions.
    prediction(predicted, true positions, skeleton): the family's predictions (:attr:`MetricFamily.predict`)
        as positions, the joints the model does not predict filled in.
    units, metric: the page's legend of positions and window errors; error_joints(skeleton): the joints
        a window's error averages over (None: the major joints).
    """

    truth: Callable[[np.ndarray, Skeleton], np.ndarray]
    prediction: Callable[[torch.Tensor, np.ndarray, Skeleton], np.ndarray]
    units: str
    metric: str
    error_joints: Callable[[Skeleton], tuple[int, ...] | None] = lambda skeleton: None


@dataclass(frozen=True)
class MetricFamily:
    """One way of predicting and scoring a protocol's windows.

    representation: what a baseline runs in (``"rotmat"``, ``"xyz"``); unit: of the headline error.
    predict(forecaster, samples): the predictions of every window that ``score_windows`` takes.
    score_windows(pred, samples): the result dict (``posecast score --json``) against the windows' truth.
    parse(array, skeleton=, rep=, name=): one flat array of ``posecast score`` → what ``score`` takes.
    score(pred, target, protocol=, skeleton=, actions=, seed=): the result dict from parsed arrays (``seed``:
        the parsed true seed or None).
    tables: ``{Protocol.layout: Table}``; criteria: ``{Protocol.validation: per_frame → float}``, lower is better.
    result_keys: the tables a result of the family holds besides ``per_frame`` (result files are checked for them).
    curves: ``{per-frame metric: axis label}`` of the report's error curves; pck: whether it draws PCK curves.
    windows(exp-maps (N, T, J, 3), skeleton): a window's seed or target as ``score`` takes it (``posecast
        windows``); None: the family's windows cannot be exported.
    """

    name: str
    description: str
    representation: str
    unit: str
    predict: Callable[[Forecaster, ProtocolSamples], torch.Tensor]
    score_windows: Callable[[torch.Tensor, ProtocolSamples], dict]
    parse: Callable[..., torch.Tensor]
    score: Callable[..., dict]
    tables: Mapping[str, Table]
    criteria: Mapping[str, Callable[[Mapping], float]]
    result_keys: tuple[str, ...]
    curves: Mapping[str, str]
    view: FamilyView
    pck: bool = False
    windows: Callable[[np.ndarray, Skeleton], np.ndarray] | None = None


FAMILIES: Registry[MetricFamily] = Registry("metric family")


def register_family(family: MetricFamily) -> MetricFamily:
    """Add ``family`` to the registry; a second family of the same name is an error."""
    return FAMILIES.add(family.name, family)


def _seed(samples: ProtocolSamples) -> torch.Tensor:
    return torch.from_numpy(np.asarray(samples.seed, dtype=np.float32))  # a view: the forecaster reads it in batches


def _rotmat(expmap: np.ndarray) -> torch.Tensor:
    return expmap_to_rotmat(torch.as_tensor(expmap, dtype=torch.float64))


# ------------------------------------------------------------------------------------ rotations


def _predict_rotations(forecaster: Forecaster, samples: ProtocolSamples) -> torch.Tensor:
    if forecaster.rep == "xyz":
        positions = [p for p in PROTOCOLS.values() if p.family.representation == "xyz"]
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
    """Exp-map rows (N, T, K·3) of the major joints: what the rotation metrics score (SPEC §4)."""
    major = np.ascontiguousarray(expmap[..., list(skeleton.major_joints), :], dtype=np.float32)
    return major.reshape(*major.shape[:-2], -1)


def _rotation_view(pred: torch.Tensor, truth: np.ndarray, skeleton: Skeleton) -> np.ndarray:
    # projected as the metrics project it (SPEC §4): raw matrices need not be rotations
    return positions_of(skeleton.full_from_major(project_to_rotation(pred)), skeleton)


_UNTIL = Table(
    rows=until_rows,
    title=lambda protocol: "values until t (sums; PCK as AUC)",
    compare=until_comparison,
    report_layouts=("short", "long"),
    legend=UNTIL_LEGEND,
)
_PER_ACTION = Table(
    rows=per_action_rows,
    title=lambda protocol: "per-frame Euler error (rad) per action",
    compare=per_action_comparison,
    report_layouts=("h36m",),
    legend=PER_ACTION_LEGEND,
)

# protocol: SPEC §4 — the rotation metrics (with the tables of SPEC §5), scored on local rotations.
ROTATION = register_family(
    MetricFamily(
        name="rotation",
        description="Euler, joint-angle, positional error and PCK of local rotations (SPEC §4)",
        representation="rotmat",
        unit="rad",
        predict=_predict_rotations,
        score_windows=_score_rotation_windows,
        parse=parse_rotations,
        score=score_rotations,
        tables={"until": _UNTIL, "per_action": _PER_ACTION},
        criteria={
            # protocol: SPEC §4 — "until t" sums per-frame means (AMASS: the first frames' joint angle, SPEC §6)
            "joint_angle_sum": lambda per_frame: float(np.sum(per_frame["joint_angle"])),
            "euler_mean": lambda per_frame: float(np.mean(per_frame["euler"])),
        },
        result_keys=("until",),
        curves={
            "euler": "Euler angle error (rad)",
            "joint_angle": "joint angle error (rad)",
            "positional": "positional error (thigh units)",
        },
        pck=True,
        windows=_expmap_rows,
        view=FamilyView(
            truth=_modelled_positions, prediction=_rotation_view, units="thigh units", metric=POSITIONAL_METRIC
        ),
    )
)


# ------------------------------------------------------------------------------------ positions


def _predict_positions(forecaster: Forecaster, samples: ProtocolSamples) -> torch.Tensor:
    return forecaster.predict_positions(_seed(samples), samples.target.shape[1])  # mpjpe scores in float64


def _score_position_windows(pred: torch.Tensor, samples: ProtocolSamples) -> dict:
    skeleton = samples.scoring_skeleton()
    # protocol: SPEC §7, §9 — ground truth by FK of every joint in mm, root position and rotation removed.
    target = expmap_positions_mm(samples.target, skeleton)
    return score_positions(pred, target, protocol=samples.protocol, skeleton=skeleton, actions=samples.actions)


def _parse_positions(x, *, skeleton: Skeleton, rep: str | None, name: str) -> torch.Tensor:
    return to_positions(x, skeleton=skeleton, name=name)  # positions have no representation to choose


def _positions_mm(expmap: np.ndarray, skeleton: Skeleton) -> np.ndarray:
    """Positions in mm as the MPJPE protocols score them (SPEC §7)."""
    return expmap_positions_mm(expmap, skeleton).numpy()


def _score_positions(pred: torch.Tensor, target: torch.Tensor, *, seed=None, **where) -> dict:
    return score_positions(pred, target, **where)  # the seed plays no part in MPJPE


def _positions_view(pred: torch.Tensor, truth: np.ndarray, skeleton: Skeleton) -> np.ndarray:
    # drawn as scored: the truth's unpredicted joints, the twins copied (SPEC §7, §9)
    return complete_positions(pred, torch.from_numpy(truth), skeleton).numpy()


def _mpjpe_title(protocol: Protocol) -> str:
    skeleton = get_skeleton(protocol.skeleton)
    if protocol.mpjpe_joints == "predicted":
        return f"MPJPE ({protocol.family.unit}, the {len(skeleton.position_joints)} predicted joints) per action"
    return f"MPJPE ({protocol.family.unit}, all {skeleton.num_joints} joints) per action"


# protocol: SPEC §7, §9 — MPJPE of joint positions in mm, one row per action and their average.
MPJPE = register_family(
    MetricFamily(
        name="mpjpe",
        description="MPJPE of joint positions in mm, root position and rotation removed (SPEC §7, §9)",
        representation="xyz",
        unit="mm",
        predict=_predict_positions,
        score_windows=_score_position_windows,
        parse=_parse_positions,
        score=_score_positions,
        tables={"mpjpe": Table(rows=mpjpe_rows, title=_mpjpe_title, compare=mpjpe_comparison, report_layouts=("3d",))},
        criteria={"mpjpe_mean": lambda per_frame: float(np.mean(per_frame["mpjpe"]))},
        result_keys=("average",),
        curves={"mpjpe": "MPJPE (mm)"},
        windows=lambda expmap, skeleton: _positions_mm(expmap, skeleton).astype(np.float32),
        view=FamilyView(
            truth=_positions_mm,
            prediction=_positions_view,
            units="mm",
            metric="MPJPE (SPEC §7): joint distance in mm, root position and rotation removed",
            error_joints=lambda skeleton: tuple(skeleton.position_joints),
        ),
    )
)
