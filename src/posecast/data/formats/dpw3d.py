"""3DPW (von Marcard et al. 2018): ``sequenceFiles/{train,validation,test}/*.pkl``, as the 3D-joint protocols read it.

Each file is a Python-2 pickle (strings decoded as latin-1) of a dict whose ``poses_60Hz`` is a list of
(T, 72) SMPL axis-angle arrays, one a person. A pickle can run code when it is loaded, so it is read with
:func:`posecast.fileio.load_numpy_pickle`, which builds numpy arrays and nothing else: any other global a file
names (``os.system``, ``builtins.eval``, ...) is refused with an :class:`InputError` naming the file, before it runs.

Every person becomes one sequence on ``smpl_p3d0``: the first 22 of the 24 SMPL joints, every 2nd frame
(``int(60 // 25)``: 30 fps; docs/datasets.md#3dpw). The split is the top folder (``train``, ``validation``, ``test``).
"""

from __future__ import annotations

from pathlib import Path, PurePosixPath

import numpy as np

from posecast.data.datasets import Dataset, register_dataset
from posecast.data.formats._common import check_finite
from posecast.data.motion import Motion
from posecast.errors import InputError
from posecast.fileio import load_numpy_pickle

__all__ = ["DPW3D", "DPW3D_FPS", "read_3dpw"]

DPW3D_FPS = 30.0  # protocol: docs/datasets.md#3dpw — 60 Hz strided by int(60 // 25) = 2
_SOURCE_FPS = 60.0
_BODY_JOINTS = 22  # protocol: docs/datasets.md#3dpw — 3DPW drops the last 2 of its 24 SMPL joints
_SPLITS = {"train": "train", "validation": "validation", "val": "validation", "test": "test"}


def read_3dpw(path: str | Path) -> list[Motion]:
    """Read a 3DPW sequence file → one :class:`Motion` (T', 22, 3) on ``smpl_p3d0`` at 30 fps a person."""
    data = load_numpy_pickle(path)
    if not isinstance(data, dict) or "poses_60Hz" not in data:
        keys = sorted(map(str, data)) if isinstance(data, dict) else type(data).__name__
        raise InputError(f"{path}: expected a dict with 'poses_60Hz' (a 3DPW sequence file), got {keys}")
    people = data["poses_60Hz"]
    if not isinstance(people, (list, tuple)) or not people:
        raise InputError(f"{path}: 'poses_60Hz' must be a non-empty list of (T, 72) arrays, one a person")
    motions = []
    for k, poses in enumerate(people):
        try:
            poses = np.asarray(poses)
        except (ValueError, TypeError, RecursionError) as err:  # ragged, or nested deeper than numpy's 64 axes
            reason = " ".join(str(err).split()) or type(err).__name__
            raise InputError(f"{path}: 'poses_60Hz'[{k}] is not a (T, 72) array of numbers ({reason})") from None
        if poses.ndim != 2 or poses.shape[1] != 72 or poses.shape[0] == 0 or poses.dtype.kind != "f":
            raise InputError(
                f"{path}: 'poses_60Hz'[{k}] must be a (T, 72) float array, got {poses.dtype} {poses.shape}"
            )
        check_finite(poses, where=f"{path} (person {k})")
        stride = int(_SOURCE_FPS // 25)  # protocol: docs/datasets.md#3dpw — every 2nd frame: 30 fps
        body = poses[::stride].reshape(-1, 24, 3)[:, :_BODY_JOINTS]
        meta = {
            "source": str(path),
            "source_fps": _SOURCE_FPS,
            "source_frames": len(poses),
            "stride": stride,
            "person": k,
        }
        motions.append(Motion(expmap=body, trans=None, fps=DPW3D_FPS, skeleton="smpl_p3d0", meta=meta))
    return motions


def _split(motion: Motion, rel: str, seed: int) -> str:
    top = PurePosixPath(rel).parts[0]
    if top not in _SPLITS:
        raise InputError(f"{rel}: a 3DPW file must sit in train/, validation/ or test/ of sequenceFiles/")
    return _SPLITS[top]


DPW3D = register_dataset(
    Dataset(
        name="3dpw",
        reader=read_3dpw,
        skeleton="smpl_p3d0",
        fps=DPW3D_FPS,
        source_fps=_SOURCE_FPS,
        suffixes=(".pkl",),  # not a layout: a file holds several people, view/render read one motion
        split=_split,
        record=lambda motion: {"subject": str(motion.meta["person"])},
        description="3DPW sequenceFiles/*.pkl for the 3D-joint protocol 3dpw-3d (Python-2 pickles, numpy arrays "
        "only), every person",
    )
)
