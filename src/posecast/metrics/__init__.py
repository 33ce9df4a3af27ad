"""Metrics: Euler, joint angle, positional, PCK and their tables (docs/protocols/rotation.md); MPJPE
(docs/protocols/mpjpe.md); the stochastic benchmark (APD, ADE, FDE, MMADE, MMFDE, CMD, FID)."""

from posecast.lazy import lazy_exports

__all__, __getattr__, __dir__ = lazy_exports(
    __name__,
    {
        "posecast.metrics.aggregation": (
            "auc",
            "auc_threshold_count",
            "until",
        ),
        "posecast.metrics.cmd": (
            "H36M_ACTIONS",
            "H36M_CMD_CONSTANTS",
            "HUMANEVA_ACTIONS",
            "HUMANEVA_CMD_CONSTANTS",
            "action_class",
            "action_classes",
            "cmd",
            "cmd_constants",
            "motion_curves",
        ),
        "posecast.metrics.euler": (
            "euler_error_batched",
            "euler_error_from_angles",
            "euler_error_per_sample",
        ),
        "posecast.metrics.fid": (
            "FIDClassifier",
            "FIDScorer",
            "FeatureMoments",
            "INITIAL_STATES",
            "frechet_distance",
            "initial_states",
            "load_fid_classifier",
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
        "posecast.metrics.multimodal": (
            "AVERAGING_RULES",
            "Averaged",
            "MultimodalSets",
            "average",
            "multimodal_sets",
        ),
        "posecast.metrics.stochastic": (
            "JOINT_METRICS",
            "METRICS",
            "MULTIMODAL_JOINT_METRICS",
            "StochasticScorer",
            "augmented_futures",
            "score_chunks",
            "window_metrics",
        ),
    },
)
