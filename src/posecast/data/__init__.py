"""Motion data: format readers, the prepared store, windows, features and normalization."""

from posecast.lazy import lazy_exports

__all__, __getattr__, __dir__ = lazy_exports(
    __name__,
    {
        "posecast.data.datasets": (
            "Dataset",
            "Layout",
            "get_dataset",
            "list_datasets",
            "read_motion",
            "register_dataset",
        ),
        "posecast.data.features": (
            "feature_size",
            "from_features",
            "to_features",
        ),
        "posecast.data.formats": (
            "read_amass",
            "read_cmu",
            "read_h36m",
            "read_h36m_rows",
        ),
        "posecast.data.motion": ("Motion",),
        "posecast.data.normalization": (
            "Normalizer",
            "fit_normalizer",
        ),
        "posecast.data.prepare": (
            "PrepareReport",
            "prepare",
        ),
        "posecast.data.resampling": ("resample_motion",),
        "posecast.data.rows": (
            "expmap_joints_to_rows",
            "infer_rep",
            "rows_to_expmap_joints",
            "rows_to_rotations",
        ),
        "posecast.data.store": (
            "MotionStore",
            "SequenceRecord",
            "StoreWriter",
        ),
        "posecast.data.synthetic": (
            "generate",
            "write_synthetic_store",
        ),
        "posecast.data.windows": (
            "amass_test_windows",
            "amass_validation_windows",
            "random_windows",
            "srnn_windows",
        ),
    },
)
