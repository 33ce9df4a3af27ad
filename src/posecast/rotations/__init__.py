"""Rotation representations (a thin layer over roma) and the exact functions the protocols need."""

from posecast.rotations.conversions import (
    REPRESENTATION_SIZES,
    convert,
    expmap_to_quat,
    expmap_to_rotmat,
    quat_continuous,
    quat_multiply,
    quat_normalize,
    quat_to_expmap,
    quat_to_rotmat,
    rotmat_to_expmap,
    rotmat_to_quat,
)
from posecast.rotations.protocol import (
    geodesic_angle,
    project_to_rotation,
    quat_to_euler_zyx,
    rotmat_to_euler_martinez,
    wrap_angle,
)

__all__ = [
    "REPRESENTATION_SIZES",
    "convert",
    "expmap_to_quat",
    "expmap_to_rotmat",
    "quat_continuous",
    "quat_multiply",
    "quat_normalize",
    "quat_to_expmap",
    "quat_to_rotmat",
    "rotmat_to_expmap",
    "rotmat_to_quat",
    "geodesic_angle",
    "project_to_rotation",
    "quat_to_euler_zyx",
    "rotmat_to_euler_martinez",
    "wrap_angle",
]
