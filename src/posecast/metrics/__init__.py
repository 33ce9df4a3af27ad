"""Metrics of the SPL evaluation (docs/protocols/rotation.md): Euler, joint angle, positional, PCK and their tables."""

from posecast.lazy import lazy_exports

__all__, __getattr__, __dir__ = lazy_exports(
    __name__,
    {
        "posecast.metrics.aggregation": (
            "auc",
            "auc_threshold_count",
            "until",
        ),
        "posecast.metrics.euler": (
            "euler_error_batched",
            "euler_error_from_angles",
            "euler_error_per_sample",
        ),
        "posecast.metrics.kinematic": (
            "PCK_THRESHOLDS",
            "joint_angle_error",
            "joint_distances",
            "pck",
            "positional_error",
        ),
        "posecast.metrics.per_frame": ("per_frame_metrics",),
        "posecast.metrics.positions": (
            "complete_positions",
            "mpjpe",
        ),
        "posecast.metrics.realism": (
            "bone_length_spread",
            "bone_lengths",
        ),
    },
)
