"""CMU motion capture in the exp-map benchmark format of Li et al. (CVPR 2018).

File layout, field by field
---------------------------
- Path ``{train,test}/{action}/{action}_{n}.txt``: comma separated text, one frame a line.
- 117 values a frame: columns 0–2 the absolute root position (CMU ASF length units), then
  38 "joints" × 3 exp-map values (joint 0 the root orientation); 41 columns are always zero.
- Captured at 120 Hz (not stored in the file); the benchmark loaders keep every 2nd frame.
- The development copy stores the same table as ``.npz`` (key ``expmap``, (T, 117) float32).

Motions carry ``skeleton="cmu"``, the 38-joint preset of :func:`posecast.skeleton.get_skeleton`.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from posecast.data.datasets import Dataset, Layout, register_dataset
from posecast.data.formats._common import read_table
from posecast.data.motion import Motion
from posecast.data.splits import hash_split

__all__ = [
    "CMU",
    "CMU_FPS",
    "CMU_STRIDE",
    "CMU_COLUMNS",
    "CMU_NUM_JOINTS",
    "CMU_ACTIONS",
    "cmu_raw_files",
    "read_cmu_rows",
    "read_cmu",
]

#: the 8 benchmark actions of Li et al.'s split, one test file ``{action}_1`` each
#: (docs/protocols/rotation.md#cmu-euler-8).
CMU_ACTIONS = (
    "basketball",
    "basketball_signal",
    "directing_traffic",
    "jumping",
    "running",
    "soccer",
    "walking",
    "washwindow",
)

CMU_FPS = 120.0
CMU_STRIDE = 2  # protocol: docs/datasets.md#cmu — the benchmark loaders keep frames range(0, T, 2): 60 Hz
CMU_COLUMNS = 117
CMU_NUM_JOINTS = 38


def cmu_raw_files(raw: str | Path, *, split: str, action: str, subaction: int, subject=None) -> tuple[Path, ...]:
    """The files that may hold ``{split}/{action}/{action}_{subaction}`` in a raw folder (``.txt``, then ``.npz``)."""
    return tuple(Path(raw) / split / action / f"{action}_{subaction}{suffix}" for suffix in (".txt", ".npz"))


def read_cmu_rows(path: str | Path, *, downsample: bool = True) -> np.ndarray:
    """The raw (T, 117) float32 rows; every 2nd frame (60 fps) when ``downsample``."""
    rows = read_table(path, columns=CMU_COLUMNS, key="expmap")
    return np.ascontiguousarray(rows[::CMU_STRIDE]) if downsample else rows


def read_cmu(path: str | Path, *, downsample: bool = True) -> Motion:
    """Read one CMU file (``.txt`` or ``.npz``) → :class:`Motion` (T, 38, 3), ``skeleton="cmu"``.

    ``meta``: action (the parent folder), split (``train``/``test`` when the grandparent folder
    is one of them), name ``{action}/{stem}``, subaction (the stem's number, else None), source, source_fps,
    source_frames (the file's), stride.
    """
    path = Path(path)
    raw = read_cmu_rows(path, downsample=False)
    stride = CMU_STRIDE if downsample else 1
    rows = np.ascontiguousarray(raw[::stride])
    split = path.parent.parent.name if path.parent.parent.name in ("train", "test") else None
    number = path.stem.rsplit("_", 1)[-1]
    meta = {
        "action": path.parent.name,
        "subaction": int(number) if number.isdigit() else None,
        "split": split,
        "name": f"{path.parent.name}/{path.stem}",
        "source": str(path),
        "source_fps": CMU_FPS,
        "source_frames": len(raw),
        "stride": stride,
    }
    expmap = rows[:, 3:].reshape(len(rows), CMU_NUM_JOINTS, 3)
    return Motion(expmap=expmap, trans=rows[:, :3], fps=CMU_FPS / stride, skeleton="cmu", meta=meta)


def _split(motion: Motion, rel: str, seed: int) -> str:
    # Outside train/test folders: a train/test hash split (validation reuses test, as for H3.6M).
    return motion.meta["split"] or hash_split(rel, seed=seed, fractions=(0.9, 0.0, 0.1))


CMU = register_dataset(
    Dataset(
        name="cmu",
        reader=read_cmu,
        skeleton="cmu",
        fps=CMU_FPS / CMU_STRIDE,
        source_fps=CMU_FPS,
        layouts=(Layout(CMU_COLUMNS, key="expmap"),),
        split_aliases={"validation": "test"},  # protocol: docs/datasets.md#cmu — validation reuses test, as for H3.6M
        split=_split,
        record=lambda motion: {key: motion.meta[key] for key in ("action", "subaction")},
        # protocol: docs/datasets.md#cmu — Li et al. and LTD train on the 8 actions; walking_extra only with --include
        actions=CMU_ACTIONS,
        options=("include",),
        raw_files=cmu_raw_files,
        description="CMU mocap exp-map rows of Li et al., {train,test}/{action}/{action}_{n}.txt",
    )
)
