"""The built-in datasets: importing this module imports every module that registers one.

:data:`posecast.data.datasets.DATASETS` imports it on its first read (so the built-in entries come before
any a user registers later). A new built-in dataset is one import here, of the module that registers it
beside its reader; ``tests/data/test_datasets.py`` checks that every module of ``data.formats`` that
registers a dataset is imported here.
"""

from __future__ import annotations

from posecast.data import synthetic
from posecast.data.formats import amass, bvh_dataset, cmu, dpw3d, h36m, videopose3d

__all__ = ["BUILT_IN_MODULES"]

#: the modules that register the built-in datasets
BUILT_IN_MODULES = (amass, bvh_dataset, cmu, dpw3d, h36m, synthetic, videopose3d)
