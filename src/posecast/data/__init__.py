"""Motion data: format readers, the prepared store, windows, features and normalization."""

from posecast.data.datasets import Dataset, Layout, get_dataset, list_datasets, read_motion, register_dataset
from posecast.data.features import (
    expmap_rows_to_joints,
    feature_size,
    from_features,
    joints_to_expmap_rows,
    to_features,
)
from posecast.data.formats import read_amass, read_cmu, read_h36m, read_h36m_rows
from posecast.data.motion import Motion
from posecast.data.normalization import Normalizer, fit_normalizer
from posecast.data.prepare import PrepareReport, prepare
from posecast.data.resampling import resample_motion
from posecast.data.store import MotionStore, SequenceRecord, StoreWriter
from posecast.data.synthetic import generate, write_synthetic_store
from posecast.data.windows import amass_test_windows, amass_validation_windows, random_windows, srnn_windows

__all__ = [
    "Dataset",
    "Layout",
    "get_dataset",
    "list_datasets",
    "register_dataset",
    "Motion",
    "MotionStore",
    "Normalizer",
    "PrepareReport",
    "SequenceRecord",
    "StoreWriter",
    "amass_test_windows",
    "amass_validation_windows",
    "expmap_rows_to_joints",
    "feature_size",
    "fit_normalizer",
    "from_features",
    "generate",
    "joints_to_expmap_rows",
    "prepare",
    "random_windows",
    "read_amass",
    "read_cmu",
    "read_h36m",
    "read_h36m_rows",
    "read_motion",
    "resample_motion",
    "srnn_windows",
    "to_features",
    "write_synthetic_store",
]
