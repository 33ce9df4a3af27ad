"""One reader per original motion format; each returns a :class:`~posecast.data.motion.Motion`."""

from __future__ import annotations

from pathlib import Path

from posecast.data.formats.amass import read_amass
from posecast.data.formats.cmu import read_cmu, read_cmu_rows
from posecast.data.formats.h36m import H36M_ACTIONS, parse_h36m_name, read_h36m, read_h36m_rows
from posecast.data.motion import Motion
from posecast.errors import InputError

__all__ = [
    "DATASETS",
    "H36M_ACTIONS",
    "parse_h36m_name",
    "read_amass",
    "read_cmu",
    "read_cmu_rows",
    "read_h36m",
    "read_h36m_rows",
    "read_motion",
]

#: dataset name → reader(path) -> Motion
DATASETS = {"h36m": read_h36m, "amass": read_amass, "cmu": read_cmu}


def read_motion(path: str | Path, *, dataset: str) -> Motion:
    """Read ``path`` with the reader of ``dataset`` (``h36m`` | ``amass`` | ``cmu``), at the protocol rate."""
    if dataset not in DATASETS:
        raise InputError(f"unknown dataset {dataset!r}; expected one of {', '.join(DATASETS)}")
    return DATASETS[dataset](path)
