"""Skeletons (SMPL, H3.6M, CMU) and vectorized forward kinematics."""

from posecast.skeleton import skeleton as _skeleton
from posecast.skeleton.sides import CENTRE, LEFT, RIGHT, joint_sides, mirror_joints
from posecast.skeleton.skeleton import (
    REPRESENTATIONS,
    SKELETON_NAMES,
    Skeleton,
    get_skeleton,
    resolve_skeleton,
    skeleton_from_dict,
    skeletons_from_json,
)

__all__ = [
    "REPRESENTATIONS",
    "Skeleton",
    "get_skeleton",
    "resolve_skeleton",
    "skeleton_from_dict",
    "skeletons_from_json",
    "SKELETON_NAMES",
    "joint_sides",
    "mirror_joints",
    "LEFT",
    "RIGHT",
    "CENTRE",
    "SMPL",
    "H36M",
]


def __getattr__(name: str):
    if name in ("SMPL", "H36M"):
        return getattr(_skeleton, name)
    raise AttributeError(name)
