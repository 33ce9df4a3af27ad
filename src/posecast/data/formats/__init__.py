"""One reader per original motion format; each returns a :class:`~posecast.data.motion.Motion`.

Importing this package registers each format's :class:`~posecast.data.datasets.Dataset` entry.
"""

from __future__ import annotations

from posecast.data.formats import bvh_dataset, dpw3d, videopose3d  # noqa: F401  (register "bvh", "3dpw", ...)
from posecast.data.formats.amass import read_amass
from posecast.data.formats.cmu import read_cmu, read_cmu_rows
from posecast.data.formats.h36m import H36M_ACTIONS, parse_h36m_name, read_h36m, read_h36m_rows

__all__ = [
    "H36M_ACTIONS",
    "parse_h36m_name",
    "read_amass",
    "read_cmu",
    "read_cmu_rows",
    "read_h36m",
    "read_h36m_rows",
]
