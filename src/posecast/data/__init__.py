"""Motion data: format readers, the prepared store, windows, features and normalization."""

from posecast.data.datasets import Dataset, Layout, get_dataset, list_datasets, read_motion, register_dataset
from posecast.data.features import feature_size, from_features, to_features
from posecast.data.formats import read_amass, read_cmu, read_h36m, read_h36m_rows
from posecast.data.motion import Motion
from posecast.data.normalization import Normalizer, fit_normalizer
from posecast.data.prepare import PrepareReport, prepare
from posecast.data.resampling import resample_motion
from posecast.data.rows import expmap_joints_to_rows, infer_rep, rows_to_expmap_joints, rows_to_rotations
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
    "expmap_joints_to_rows",
    "feature_size",
    "fit_normalizer",
    "from_features",
    "generate",
    "infer_rep",
    "prepare",
    "random_windows",
    "read_amass",
    "read_cmu",
    "read_h36m",
    "read_h36m_rows",
    "read_motion",
    "resample_motion",
    "rows_to_expmap_joints",
    "rows_to_rotations",
    "srnn_windows",
    "to_features",
    "write_synthetic_store",
]
