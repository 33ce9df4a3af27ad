"""Metrics of the SPL evaluation (SPEC §4): Euler, joint angle, positional, PCK and their tables."""

from posecast.metrics.aggregation import auc, auc_threshold_count, until
from posecast.metrics.euler import euler_error_batched, euler_error_from_angles, euler_error_per_sample
from posecast.metrics.kinematic import PCK_THRESHOLDS, joint_angle_error, joint_distances, pck, positional_error
from posecast.metrics.per_frame import per_frame_metrics
from posecast.metrics.positions import complete_positions, mpjpe

__all__ = [
    "PCK_THRESHOLDS",
    "auc",
    "auc_threshold_count",
    "until",
    "euler_error_batched",
    "euler_error_from_angles",
    "euler_error_per_sample",
    "joint_angle_error",
    "joint_distances",
    "pck",
    "positional_error",
    "per_frame_metrics",
    "complete_positions",
    "mpjpe",
]
