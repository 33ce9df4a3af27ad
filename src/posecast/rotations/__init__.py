"""Rotation representations (a thin layer over roma) and the exact functions the protocols need."""

from posecast.lazy import lazy_exports

__all__, __getattr__, __dir__ = lazy_exports(
    __name__,
    {
        "posecast.rotations.sizes": ("REPRESENTATION_SIZES",),
        "posecast.rotations.conversions": (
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
        ),
        "posecast.rotations.protocol": (
            "geodesic_angle",
            "project_to_rotation",
            "quat_to_euler_zyx",
            "rotmat_to_euler_martinez",
            "wrap_angle",
        ),
    },
)
