"""Flat pose rows → per-joint rotations: the one reading of ``(..., F)`` arrays that ``score``,
``render``, ``export``, ``view`` and :class:`~posecast.forecaster.Forecaster` share.

A row of F values is one frame: K·D (the major joints) or J·D (every joint) values for D = 9
(``rotmat``, row-major), 4 (``quat``, w first) or 3 (``expmap``), or the dataset's raw exp-map row
of 3 + 3J values (root position, then every joint's exp-map: Martinez's 99 H3.6M columns, Li et
al.'s 117 CMU ones), whose root position is dropped.
"""

from __future__ import annotations

import numpy as np
import torch

from posecast.errors import InputError, all_finite
from posecast.rotations import REPRESENTATION_SIZES, convert
from posecast.rotations.protocol import rotation_defects
from posecast.skeleton import Skeleton

__all__ = [
    "ROTATION_TOLERANCE",
    "raw_row_size",
    "infer_rep",
    "fits_rotation_rows",
    "rows_to_rotations",
    "check_rotations",
    "rows_to_expmap_joints",
    "expmap_joints_to_rows",
]

#: largest |RᵀR − I| of a rotation matrix given as ground truth (a network's raw output need not be one).
ROTATION_TOLERANCE = 1e-3
_ZERO_QUATERNION = 1e-6
#: median rotation angle (radians) above which exp-map rows are no angles (joint positions in mm are hundreds)
_EXPMAP_MEDIAN_LIMIT = 2 * np.pi
_UNIT_SAMPLE = 1 << 20  # exp-maps the median is taken over (spread over the array)


def raw_row_size(skeleton: Skeleton) -> int:
    """Values a frame of the dataset's raw exp-map rows: 3 root position + 3 per joint."""
    return 3 + 3 * skeleton.num_joints


def _row_sizes(skeleton: Skeleton, rep: str) -> dict[int, str]:
    d = REPRESENTATION_SIZES[rep]
    sizes = {skeleton.num_major * d: "major joints", skeleton.num_joints * d: "all joints"}
    if rep == "expmap":
        sizes[raw_row_size(skeleton)] = "raw rows"
    return sizes


def _accepted(skeleton: Skeleton, rep: str) -> str:
    return " or ".join(f"{size} ({what})" for size, what in _row_sizes(skeleton, rep).items())


def fits_rotation_rows(features: int, *, skeleton: Skeleton) -> bool:
    """Whether rows of ``features`` values a frame are rotation rows of ``skeleton`` in some representation."""
    return any(features in _row_sizes(skeleton, rep) for rep in REPRESENTATION_SIZES)


def infer_rep(features: int, *, skeleton: Skeleton, name: str = "array") -> str:
    """The rotation representation that rows of ``features`` values must be on ``skeleton``; for
    the presets every count names one representation."""
    found = [rep for rep in REPRESENTATION_SIZES if features in _row_sizes(skeleton, rep)]
    if len(found) == 1:
        return found[0]
    if found:
        raise InputError(
            f"{name} has {features} values a frame, which fits {' and '.join(found)}: give the representation (--rep)"
        )
    accepted = "; ".join(f"{rep} {_accepted(skeleton, rep)}" for rep in REPRESENTATION_SIZES)
    raise InputError(f"{name} has {features} values a frame; {skeleton.name} takes {accepted}")


def rows_to_rotations(
    x, *, skeleton: Skeleton, rep: str | None = None, name: str = "array", truth: bool = False
) -> torch.Tensor:
    """Rows (..., F) → local rotation matrices (..., K or J, 3, 3) of the major or of every joint.

    ``rep=None`` infers the representation from F (:func:`infer_rep`). Quaternions are normalized;
    rotation matrices are returned as given (the metrics project predictions: docs/protocols/rotation.md#the-metrics)
    and keep a float32 input's dtype (a whole float64 copy would double the memory); the other representations are
    converted in float64. ``truth``: the rows are ground truth, so rotation-matrix rows must be rotations
    (:func:`check_rotations`).
    """
    if rep is not None and rep not in REPRESENTATION_SIZES:
        raise InputError(f"unknown representation {rep!r}; expected one of {', '.join(REPRESENTATION_SIZES)}")
    x = x if torch.is_tensor(x) else torch.as_tensor(_numbers(x, name))
    if not x.is_floating_point():
        raise InputError(f"{name} holds {x.dtype} values, expected floating-point numbers")
    if x.dim() < 1:
        raise InputError(f"{name} must have shape (..., F) of rows, got a scalar")
    features = x.shape[-1]
    rep = rep or infer_rep(features, skeleton=skeleton, name=name)
    if rep != "rotmat" or x.dtype not in (torch.float32, torch.float64):
        x = x.to(torch.float64)
    if not all_finite(x):
        raise InputError(f"{name} holds NaN or Inf values")
    if features not in _row_sizes(skeleton, rep):
        raise InputError(
            f"{name} has {features} values a frame; {skeleton.name} {rep} takes {_accepted(skeleton, rep)}"
        )
    if features == raw_row_size(skeleton) and rep == "expmap":
        joints = rows_to_expmap_joints(x, skeleton=skeleton, name=name)
    else:
        joints = x.unflatten(-1, (-1, REPRESENTATION_SIZES[rep]))  # (..., K or J, D)
    if rep == "expmap":
        _check_angles(joints, name)
    if rep == "quat":
        norms = joints.norm(dim=-1, keepdim=True)
        if bool((norms < _ZERO_QUATERNION).any()):
            raise InputError(f"{name} holds zero-norm quaternions, which are not rotations")
        joints = joints / norms
    rot = convert(joints, rep, "rotmat").unflatten(-1, (3, 3))
    if truth and rep == "rotmat":  # quaternions and exp-maps are rotations by construction
        check_rotations(rot, name)
    return rot


def _check_angles(joints: torch.Tensor, name: str) -> None:
    """Exp-maps are angles of a few radians: rows of positions in mm read as exp-maps would score as rotations."""
    flat = joints.reshape(-1, 3)
    angles = flat[:: max(1, flat.shape[0] // _UNIT_SAMPLE)].norm(dim=-1)
    median = float(angles.median()) if angles.numel() else 0.0
    if median > _EXPMAP_MEDIAN_LIMIT:
        raise InputError(
            f"{name}: its exp-maps turn by {median:.3g} radians (median), not a rotation's few; "
            "these look like joint positions (mm), which a positions (3D) protocol scores"
        )


def _numbers(x, name: str) -> np.ndarray:
    x = np.asarray(x)
    if x.dtype.kind != "f":
        raise InputError(f"{name} holds {x.dtype} values, expected floating-point numbers")
    return x


def check_rotations(rot: torch.Tensor, name: str, *, chunk: int = 1 << 16) -> None:
    """An :class:`InputError` unless every (..., 3, 3) matrix is a rotation: |RᵀR − I| ≤
    :data:`ROTATION_TOLERANCE` and det R > 0."""
    # In the input's dtype and ``chunk`` matrices at a time: a 1e-3 tolerance needs no float64 copy.
    flat = rot.reshape(-1, 3, 3)
    error, positive = 0.0, True
    for begin in range(0, flat.shape[0], chunk):
        orthogonality, det = rotation_defects(flat[begin : begin + chunk])
        error = max(error, float(orthogonality.amax()))
        positive = positive and bool((det > 0).all())  # with RᵀR ≈ I, det is ±1: its sign tells a reflection
    if error > ROTATION_TOLERANCE or not positive:
        raise InputError(
            f"{name} is not made of rotation matrices (largest |RᵀR − I| = {error:.3g}); check the representation"
        )


def rows_to_expmap_joints(rows, *, skeleton: Skeleton, name: str = "array"):
    """Exp-map rows (..., 3J) or raw rows (..., 3 + 3J) → (..., J, 3) exp-maps; numpy or torch.

    Joint j is columns 3j … 3j+2 (after the 3 root-position columns of a raw row).
    """
    j, features = skeleton.num_joints, rows.shape[-1]
    if features == raw_row_size(skeleton):
        rows = rows[..., 3:]
    elif features != 3 * j:
        raise InputError(
            f"{name} has {features} values a frame; {skeleton.name} exp-maps take rows of {3 * j} (all joints) "
            f"or {raw_row_size(skeleton)} (raw rows), or (N, T, {j}, 3) joints"
        )
    return rows.reshape(*rows.shape[:-1], j, 3)


def expmap_joints_to_rows(joints, *, root_position=None):
    """(..., J, 3) exp-maps → raw rows (..., 3 + 3J); columns 0–2 from ``root_position`` (..., 3) or zero."""
    if joints.shape[-1] != 3 or len(joints.shape) < 2:
        raise InputError(f"expected (..., J, 3) exp-maps, got {tuple(joints.shape)}")
    flat = joints.reshape(*joints.shape[:-2], 3 * joints.shape[-2])
    if isinstance(joints, torch.Tensor):
        root = torch.zeros_like(flat[..., :3]) if root_position is None else torch.as_tensor(root_position).to(flat)
        return torch.cat([root, flat], dim=-1)
    root = np.zeros_like(flat[..., :3]) if root_position is None else np.asarray(root_position, dtype=flat.dtype)
    return np.concatenate([root, flat], axis=-1)
