"""Human3.6M in the exponential-map format of Martinez et al. (the ``h3.6m`` release).

File layout, field by field
---------------------------
- Path ``S{subject}/{action}_{subaction}.txt``: comma separated text, one frame a line, 50 fps.
- 99 values a frame: columns 0–2 the root position (Martinez stores the per-frame root
  translation there), then 32 joints × 3 exp-map values: joint j at columns ``3+3j .. 3+3j+2``.
  Joint 0 is the root orientation; the joint order is ``get_skeleton("h36m").joint_names`` (skeletons.json).
- The development copy stores the same table as ``.npz`` (key ``expmap``, shape (T, 99), float32),
  same relative path with ``.npz``.

The h36m-srnn protocol scores Martinez's rows as they are, so :func:`read_h36m_rows` gives the raw
(T, 99) table; :class:`~posecast.data.motion.Motion` keeps the same numbers split into ``trans``
(columns 0–2) and ``expmap`` (columns 3–98), and ``rows.expmap_joints_to_rows`` rebuilds the rows.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from posecast.data.datasets import Dataset, Layout, register_dataset
from posecast.data.formats._common import read_table
from posecast.data.motion import Motion
from posecast.errors import InputError

__all__ = [
    "H36M_ACTIONS",
    "H36M_FPS",
    "H36M_STRIDE",
    "H36M_COLUMNS",
    "H36M_TRAIN_SUBJECTS",
    "H36M_TEST_SUBJECTS",
    "H36M",
    "h36m_raw_files",
    "parse_h36m_name",
    "read_h36m_rows",
    "read_h36m",
]

#: the 15 actions (docs/datasets.md#h36m), in the order of Martinez's code.
H36M_ACTIONS = (
    "walking",
    "eating",
    "smoking",
    "discussion",
    "directions",
    "greeting",
    "phoning",
    "posing",
    "purchases",
    "sitting",
    "sittingdown",
    "takingphoto",
    "waiting",
    "walkingdog",
    "walkingtogether",
)
H36M_FPS = 50.0
H36M_STRIDE = 2  # protocol: docs/datasets.md#h36m — 25 fps: the even frames of the 50 fps file (Martinez keeps x[::2])
H36M_COLUMNS = 99
H36M_NUM_JOINTS = 32
H36M_TRAIN_SUBJECTS = (1, 6, 7, 8, 9, 11)  # docs/datasets.md#h36m
H36M_TEST_SUBJECTS = (5,)  # test and validation (docs/datasets.md#h36m)

_RAW_SUFFIXES = (".txt", ".npz")  # the release's text, then the development copy's archive
_NAME = re.compile(r"^(?P<action>[a-z]+)_(?P<sub>\d+)$")
_SUBJECT = re.compile(r"^S(?P<subject>\d+)$")


def parse_h36m_name(path: str | Path) -> dict:
    """``.../S5/walking_1.txt`` → ``{"subject": 5, "action": "walking", "subaction": 1, "name": "S5/walking_1"}``.

    Raises :class:`InputError` for a name outside the ``S{subject}/{action}_{sub}`` pattern or an
    action that is not one of the benchmark's 15 (docs/datasets.md#h36m).
    """
    path = Path(path)
    subject = _SUBJECT.match(path.parent.name)
    name = _NAME.match(path.stem)
    if subject is None or name is None:
        raise InputError(f"{path}: not an H3.6M file name (expected S{{subject}}/{{action}}_{{subaction}}.txt)")
    action = name["action"]
    if action not in H36M_ACTIONS:
        raise InputError(f"{path}: unknown H3.6M action {action!r}")
    subj = int(subject["subject"])
    return {"subject": subj, "action": action, "subaction": int(name["sub"]), "name": f"S{subj}/{path.stem}"}


def h36m_raw_files(raw: str | Path, *, subject: int, action: str, subaction: int, split=None) -> tuple[Path, ...]:
    """The files that may hold ``S{subject}/{action}_{subaction}`` in a raw folder (``.txt``, then ``.npz``)."""
    return tuple(Path(raw) / f"S{subject}" / f"{action}_{subaction}{suffix}" for suffix in _RAW_SUFFIXES)


def read_h36m_rows(path: str | Path, *, downsample: bool = True) -> np.ndarray:
    """The raw Martinez rows: (T, 99) float32; at 25 fps when ``downsample`` (else the 50 fps source)."""
    rows = read_table(path, columns=H36M_COLUMNS, key="expmap")
    return np.ascontiguousarray(rows[::H36M_STRIDE]) if downsample else rows


def read_h36m(path: str | Path, *, downsample: bool = True) -> Motion:
    """Read one H3.6M file (``.txt`` or ``.npz`` copy) → :class:`Motion` on the ``h36m`` skeleton.

    ``expmap`` (T, 32, 3) = columns 3–98, ``trans`` (T, 3) = columns 0–2, fps 25 (50 without
    ``downsample``). ``meta``: source, source_fps, source_frames (the file's), stride, and for a file named
    ``S{subject}/{action}_{sub}`` subject, action, subaction, name (other names are read too: ``prepare`` needs
    the subject, not ``view``).
    """
    try:
        info = parse_h36m_name(path)
    except InputError as err:
        if "not an H3.6M file name" not in str(err):
            raise
        info = {}
    raw = read_h36m_rows(path, downsample=False)
    stride = H36M_STRIDE if downsample else 1
    rows = np.ascontiguousarray(raw[::stride])
    expmap = rows[:, 3:].reshape(len(rows), H36M_NUM_JOINTS, 3)
    meta = {**info, "source": str(path), "source_fps": H36M_FPS, "source_frames": len(raw), "stride": stride}
    return Motion(expmap=expmap, trans=rows[:, :3], fps=H36M_FPS / stride, skeleton="h36m", meta=meta)


def _split(motion: Motion, rel: str, seed: int) -> str:
    subject = parse_h36m_name(motion.meta["source"])["subject"]  # a name outside the scheme fails here
    if subject in H36M_TRAIN_SUBJECTS:
        return "train"
    if subject in H36M_TEST_SUBJECTS:
        return "test"
    raise InputError(
        f"{motion.meta['source']}: subject S{subject} is neither a training subject of the benchmark "
        f"(S{', S'.join(map(str, H36M_TRAIN_SUBJECTS))}) nor its test subject (S5)"
    )


def _record(motion: Motion) -> dict:
    return {key: motion.meta[key] for key in ("name", "action", "subject", "subaction")}


H36M = register_dataset(
    Dataset(
        name="h36m",
        description="Human3.6M exp-map rows of Martinez et al., S{subject}/{action}_{sub}.txt",
        layouts=(Layout(H36M_COLUMNS, key="expmap"),),
        reader=read_h36m,
        source_fps=H36M_FPS,
        fps=H36M_FPS / H36M_STRIDE,  # protocol: docs/datasets.md#h36m — the even frames
        skeleton="h36m",
        split=_split,
        split_aliases={"validation": "test"},  # protocol: docs/datasets.md#h36m — subject 5 tests and validates
        record=_record,
        actions=H36M_ACTIONS,
        raw_files=h36m_raw_files,
    )
)
