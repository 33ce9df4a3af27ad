"""Skeletons (SMPL, H3.6M, CMU) and vectorized forward kinematics."""

from posecast.lazy import lazy_exports

__all__, __getattr__, __dir__ = lazy_exports(
    __name__,
    {
        "posecast.skeleton.sides": (
            "CENTRE",
            "LEFT",
            "RIGHT",
            "joint_sides",
            "mirror_joints",
        ),
        "posecast.skeleton.skeleton": (
            "REPRESENTATIONS",
            "SKELETON_NAMES",
            "Skeleton",
            "get_skeleton",
            "resolve_skeleton",
            "skeleton_from_dict",
            "skeletons_from_json",
            "SMPL",
            "H36M",
        ),
    },
)
