"""What ``posecast render`` and ``posecast export`` read: a motion file or one sample of a predictions file.

Both come out as a :class:`Clip`: local rotation matrices of every joint of a skeleton, per track.

- Motion files of any registered dataset (``posecast list datasets``): the format is the
  :class:`~posecast.data.datasets.Layout` that matches the file's suffix, ``.npz`` array and values
  a frame, read by that dataset's reader (:mod:`posecast.data.datasets`).
- Predictions files: the ``posecast score`` layout, an ``.npz`` with ``pred`` and ``target``
  (N, T, F) and optionally ``seed`` (N, Ts, F), read as ``posecast score`` reads them
  (:mod:`posecast.data.rows`: K·D, J·D, or the dataset's raw exp-map rows, e.g. H3.6M's 99, CMU's 117).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import torch

from posecast.data.datasets import TEXT_SUFFIXES, dataset_fps, layouts_line, matching_datasets
from posecast.data.formats.bvh import BvhMotion
from posecast.data.motion import Motion
from posecast.data.rows import rows_to_rotations
from posecast.errors import InputError, require_file
from posecast.fileio import npz_problem
from posecast.rotations import expmap_to_rotmat, project_to_rotation
from posecast.skeleton import SKELETON_NAMES, Skeleton, get_skeleton

__all__ = [
    "Clip",
    "is_predictions_file",
    "read_motion_file",
    "motion_clip",
    "prediction_clip",
    "drawn_rotations",
]


@dataclass
class Clip:
    """Local rotations to draw or export.

    ``tracks``: ``{label: (T, J, 3, 3)}`` local rotations of every joint of ``skeleton`` (in its
    composition); ``seed``: (Ts, J, 3, 3) or None; ``trans``: ``{label: (T, 3)}`` root positions
    in the skeleton's units where known (BVH files); ``fps``; ``source`` for messages.
    ``positions``: ``{label: (T, J, 3)}`` tracks that are positions already, in the skeleton's units
    (a positions model's prediction), drawn before the rotation tracks; ``seed_positions`` (Ts, J, 3): a seed of
    positions (a clip of positions alone); ``futures``: ``{label: (K, T, J, 3)}`` the K futures of a track of a
    stochastic model (the track is the best of them), drawn faint in its panel.
    """

    skeleton: Skeleton
    fps: float
    tracks: dict[str, torch.Tensor]
    seed: torch.Tensor | None = None
    trans: dict[str, np.ndarray] = field(default_factory=dict)
    source: str = ""
    positions: dict[str, np.ndarray] = field(default_factory=dict)
    seed_positions: np.ndarray | None = None
    futures: dict[str, np.ndarray] = field(default_factory=dict)


def is_predictions_file(path: str | Path) -> bool:
    """True for an ``.npz`` holding ``pred`` (a predictions file), False for anything else."""
    path = Path(path)
    if path.suffix.lower() != ".npz" or not path.is_file():
        return False
    return "pred" in _npz_keys(path)


def _npz_keys(path: Path) -> list[str]:
    try:
        with np.load(path, allow_pickle=False) as archive:
            return list(archive.files)
    except Exception as err:  # BadZipFile, OSError, ValueError
        raise InputError(f"{path}: cannot read npz archive: {npz_problem(err)}") from None


def _text_columns(path: Path) -> int:
    try:
        with open(path) as f:
            for line in f:
                if line.strip():
                    return len(line.split(","))
    except UnicodeDecodeError:
        raise InputError(f"{path}: not a text table (binary content)") from None
    raise InputError(f"{path}: no frames")


def read_motion_file(path: str | Path) -> Motion:
    """Read a motion file of any registered dataset layout → :class:`Motion` (a :class:`BvhMotion` for ``.bvh``).

    Where a layout's ``.npz`` array is there but holds another shape, that dataset's reader says what is wrong.
    """
    path = Path(path)
    require_file(path)
    suffix = path.suffix.lower()
    if suffix == ".npz":
        columns = _npz_columns(path)
        if "pred" in columns:
            raise InputError(f"{path}: a predictions file; render one sample of it with --sample")
        found = [
            d for key, c in columns.items() if c is not None for d in matching_datasets(suffix, key=key, columns=c)
        ]
        found = found or [d for key in columns for d in matching_datasets(suffix, key=key)]  # its reader says why not
        if not found:
            raise InputError(
                f"{path}: no array of a registered dataset layout (has {sorted(columns)}; {layouts_line()})"
            )
    elif suffix in TEXT_SUFFIXES:
        columns = _text_columns(path)
        found = matching_datasets(suffix, columns=columns)
        if not found:
            raise InputError(f"{path}: {columns} values a frame match no registered dataset ({layouts_line()})")
    else:
        found = matching_datasets(suffix)
        if not found:
            raise InputError(f"{path}: unsupported file type {suffix!r} (expected a layout of {layouts_line()})")
    return found[0].reader(path)


def _npz_columns(path: Path) -> dict[str, int | None]:
    """``{array: values a frame}`` of an ``.npz`` (None for an array that is not a (T, C) table)."""
    try:
        with np.load(path, allow_pickle=False) as archive:
            shapes = {key: archive[key].shape for key in archive.files}
    except Exception as err:  # BadZipFile, OSError, ValueError (pickled content)
        raise InputError(f"{path}: cannot read npz archive: {npz_problem(err)}") from None
    return {key: shape[1] if len(shape) == 2 else None for key, shape in shapes.items()}


def _skeleton_of(motion: Motion, where: str) -> Skeleton:
    if isinstance(motion, BvhMotion) and motion.skeleton == "bvh":
        return motion.to_skeleton(name=Path(where).stem)
    if motion.skeleton not in SKELETON_NAMES:
        raise InputError(f"{where}: posecast has no {motion.skeleton!r} skeleton to draw or export this motion with")
    return get_skeleton(motion.skeleton)


def motion_clip(path: str | Path, *, start: int = 0, frames: int | None = None, trans: bool = False) -> Clip:
    """A motion file's frames ``start .. start+frames`` as a one-track clip (``"sequence"``).

    ``trans``: keep the root translation — only for BVH files, whose positions share the units
    of their offsets (the other formats store it in mm or m, not in the skeleton's thigh units).
    """
    motion = read_motion_file(path)
    skeleton = _skeleton_of(motion, str(path))
    total = motion.num_frames
    if start < 0 or start >= total:
        raise InputError(f"{path}: --start {start} is outside the {total} frames (at {motion.fps:g} fps)")
    stop = total if frames is None else start + frames
    if frames is not None and (frames < 1 or stop > total):
        raise InputError(f"{path}: frames {start}..{stop} do not fit in the {total} frames (at {motion.fps:g} fps)")
    local = expmap_to_rotmat(torch.as_tensor(motion.expmap[start:stop], dtype=torch.float64))
    clip = Clip(skeleton=skeleton, fps=motion.fps, tracks={"sequence": local}, source=str(path))
    if trans:
        if not isinstance(motion, BvhMotion) or motion.trans is None:
            raise InputError(f"{path}: root translation is only drawn for BVH files with root position channels")
        clip.trans["sequence"] = np.asarray(motion.trans[start:stop], dtype=np.float64)
    return clip


def drawn_rotations(x, *, skeleton: Skeleton, rep: str | None, name: str, where: str) -> torch.Tensor:
    """Rows (..., F) of a predictions file's ``name`` array → (..., J, 3, 3) local rotations of every
    joint, as ``posecast score`` reads them (:func:`~posecast.data.rows.rows_to_rotations`).

    The target and seed must be rotations; the prediction is drawn projected to the nearest
    rotations, as the metrics see it (docs/protocols/rotation.md#the-metrics). ``rep=None`` infers the
    representation from F.
    """
    try:
        rot = rows_to_rotations(x, skeleton=skeleton, rep=rep, name=name, truth=name != "pred").to(torch.float64)
    except InputError as err:
        raise InputError(f"{where}: {err}") from None
    if name == "pred":
        rot = project_to_rotation(rot)
    return skeleton.full_from_major(rot) if rot.shape[-3] == skeleton.num_major else rot


def prediction_clip(
    path: str | Path, *, skeleton: str, rep: str | None = None, sample: int = 0, fps: float | None = None
) -> Clip:
    """Sample ``sample`` of a predictions file → clip with tracks ``prediction`` and ``ground truth`` (and the seed).

    ``rep=None`` infers the representation from the values a frame, as ``posecast score`` does.
    """
    path = Path(path)
    require_file(path)
    if skeleton not in SKELETON_NAMES:
        raise InputError(f"{path}: unknown skeleton {skeleton!r}; expected one of {list(SKELETON_NAMES)}")
    skel = get_skeleton(skeleton)
    try:
        with np.load(path, allow_pickle=False) as archive:
            arrays = {k: np.asarray(archive[k]) for k in ("pred", "target", "seed") if k in archive.files}
    except Exception as err:
        raise InputError(f"{path}: cannot read npz archive: {npz_problem(err)}") from None
    if "pred" not in arrays:
        raise InputError(f"{path}: no 'pred' array (the 'posecast score' layout has pred and target)")
    for name, arr in arrays.items():
        if arr.ndim != 3:
            raise InputError(f"{path}: {name} must have shape (N, T, F), got {arr.shape}")
    n = arrays["pred"].shape[0]
    if not 0 <= sample < n:
        raise InputError(f"{path}: --sample {sample} is outside the {n} samples")
    rot = {k: drawn_rotations(v[sample], skeleton=skel, rep=rep, name=k, where=str(path)) for k, v in arrays.items()}
    tracks = {"prediction": rot["pred"]}
    if "target" in rot:
        tracks["ground truth"] = rot["target"]
    return Clip(skeleton=skel, fps=fps or dataset_fps(skeleton), tracks=tracks, seed=rot.get("seed"), source=str(path))
