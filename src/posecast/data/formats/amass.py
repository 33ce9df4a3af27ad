"""AMASS: SMPL(-H) axis-angle sequences.

Accepted files, field by field
------------------------------
- Official ``*_poses.npz``: ``poses`` (T, 156) float64 axis-angle (0–2 root orientation, 3–65 the
  21 body joints in SMPL order, 66–155 hand joints), ``trans`` (T, 3), ``betas`` (16,),
  ``gender`` (a str or a bytes scalar, both occur), ``mocap_framerate`` (scalar).
  Pure SMPL archives with ``poses`` (T, 72) and SMPL-X ``*_stageii.npz`` (``poses`` (T, 165),
  ``mocap_frame_rate``) are read the same way: only the body joints 0–21 are used.
- ``amass_accad_body66`` copies: ``.npz`` with only ``poses`` (T, 66) float32, 120 Hz, and their
  original comma-separated ``.txt`` form (66 values a frame). No frame rate is stored, so it
  comes from the ``fps`` argument (default 120, the ACCAD capture rate).

SMPL joint j is ``poses[:, 3j : 3j+3]``. The body is joints 0–21; SMPL's hand joints 22 and 23
are set to zero (identity), which is what the SPL protocol assumes for non-modelled joints.
The result is resampled to 60 fps (``posecast.data.resampling``; docs/datasets.md#amass).

Two dataset entries: ``amass`` (SPL's protocol, 60 fps, SMPL) and ``amass-3d`` (the 3D-joint protocols,
docs/datasets.md#amass-3d: every ``int(rate // 25)``-th frame of the 22 body joints on ``smpl_p3d0``, files split
by the sub-dataset folder they sit in, e.g. ``raw/ACCAD/...``, the papers' lists by default). ``amass`` splits by
sub-dataset too where the user lists them (``--train-sets`` ...; the same code, ``prepare.subset_splits``).
Each sequence's record keeps the file's rate (``source_fps``), raw length and stride.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from posecast.data.datasets import Dataset, Layout, register_dataset
from posecast.data.formats._common import NPZ_SUFFIXES, TEXT_SUFFIXES, check_finite, read_table
from posecast.data.motion import Motion, capture_fps_problem
from posecast.data.resampling import resample_motion
from posecast.errors import InputError, require_file
from posecast.fileio import npz_problem

__all__ = [
    "AMASS",
    "AMASS_3D",
    "AMASS_3D_FPS",
    "AMASS_3D_MIN_SOURCE_FRAMES",
    "AMASS_3D_SUBSETS",
    "AMASS_MIN_FRAMES",
    "AMASS_FPS",
    "AMASS_DEFAULT_SOURCE_FPS",
    "SMPL_NUM_JOINTS",
    "BODY_JOINTS",
    "amass_3d_stride",
    "read_amass",
    "read_amass_3d",
]

AMASS_FPS = 60.0  # the SPL protocol's frame rate (docs/datasets.md#amass)
AMASS_DEFAULT_SOURCE_FPS = 120.0  # ACCAD's capture rate, for files that do not store one
AMASS_MIN_FRAMES = 180  # protocol: docs/datasets.md#amass — SPL drops AMASS sequences shorter than 180 frames at 60 fps
SMPL_NUM_JOINTS = 24
BODY_JOINTS = 22  # SMPL joints 0–21
_POSE_WIDTHS = (66, 72, 156, 165)  # body only, SMPL, SMPL-H, SMPL-X
AMASS_3D_FPS = 30.0  # protocol: docs/datasets.md#amass-3d — 120 Hz strided by int(120 // 25) = 4
AMASS_3D_MIN_SOURCE_FRAMES = 75  # protocol: docs/datasets.md#amass-3d — 50 + 25, checked on the raw length
#: protocol: docs/datasets.md#amass-3d — HisRepItself's amass_splits (siMLPe's too), with AMASS's later
#: names of the same sets
AMASS_3D_SUBSETS = {
    "train": (
        "ACCAD",
        "MPI_Limits",
        "PosePrior",
        "CMU",
        "Eyes_Japan_Dataset",
        "KIT",
        "EKUT",
        "TotalCapture",
        "TCD_handMocap",
        "TCDHands",
    ),
    "validation": ("HumanEva", "MPI_HDM05", "HDM05", "SFU", "MPI_mosh", "MoSh"),
    "test": ("BioMotionLab_NTroje", "BMLrub"),
}


def _decode(value: np.ndarray) -> str:
    item = np.asarray(value).item()
    return item.decode("utf-8", errors="replace") if isinstance(item, bytes) else str(item)


def _numbers(archive, key: str, path: Path) -> np.ndarray:
    """Field ``key`` of an AMASS archive; a field of strings or other non-numbers is an :class:`InputError`."""
    value = np.asarray(archive[key])
    if value.dtype.kind not in "fiu" or value.dtype == np.bool_:
        raise InputError(f"{path}: {key!r} holds {value.dtype} values, expected numbers")
    return value


def _read_official(path: Path) -> tuple[np.ndarray, dict]:
    """``poses`` and the other fields of an AMASS npz archive (any of them may be absent but poses)."""
    try:
        archive = np.load(path, allow_pickle=False)
    except Exception as err:  # BadZipFile, ValueError (pickled object arrays), OSError
        raise InputError(f"{path}: cannot read npz archive: {npz_problem(err)}") from None
    if not hasattr(archive, "files"):
        raise InputError(f"{path}: a single .npy array, not an .npz archive")
    with archive:
        if "poses" not in archive.files:
            raise InputError(f"{path}: no array 'poses' in the archive (has {sorted(archive.files)})")
        try:
            poses = _numbers(archive, "poses", path)
            if poses.dtype.kind != "f":
                raise InputError(f"{path}: 'poses' holds {poses.dtype} values, expected floating-point axis-angles")
            fields = {}
            if "trans" in archive.files:
                fields["trans"] = _numbers(archive, "trans", path).astype(np.float32)
            for key in ("mocap_framerate", "mocap_frame_rate"):  # AMASS SMPL-H / SMPL-X spelling
                if key in archive.files:
                    rate = _numbers(archive, key, path)
                    if rate.size != 1:
                        raise InputError(f"{path}: {key!r} must be one number, got shape {rate.shape}")
                    fields["fps"] = float(rate.item())
            if "gender" in archive.files:
                gender = np.asarray(archive["gender"])
                if gender.dtype.kind not in "US" or gender.size != 1:
                    raise InputError(f"{path}: 'gender' must be one string, got {gender.dtype} of shape {gender.shape}")
                fields["gender"] = _decode(gender)
            if "betas" in archive.files:
                fields["betas"] = _numbers(archive, "betas", path).astype(np.float64).ravel().tolist()
        except InputError:
            raise
        except Exception as err:  # noqa: BLE001 — a damaged member of the zip (BadZipFile, EOFError, ValueError, OSError)
            raise InputError(f"{path}: cannot read npz archive: {npz_problem(err)}") from None
    if poses.ndim != 2 or poses.shape[0] == 0:
        raise InputError(f"{path}: 'poses' must be a (T, C) table with T > 0, got shape {poses.shape}")
    if poses.shape[1] not in _POSE_WIDTHS:
        want = ", ".join(map(str, _POSE_WIDTHS[:-1])) + f" or {_POSE_WIDTHS[-1]}"
        raise InputError(f"{path}: expected {want} values a frame in 'poses', got {poses.shape[1]}")
    poses = np.ascontiguousarray(poses, dtype=np.float32)
    check_finite(poses, where=path)
    if "trans" in fields:
        if fields["trans"].shape != (len(poses), 3):
            raise InputError(f"{path}: 'trans' must have shape ({len(poses)}, 3), got {fields['trans'].shape}")
        check_finite(fields["trans"], where=f"{path} (trans)")
    return poses, fields


def _read_poses(path: str | Path, fps: float | None) -> tuple[np.ndarray, dict, float]:
    """The (T, C) axis-angle table of an AMASS file, its other fields and its frame rate (``fps`` if
    given, else the file's ``mocap_framerate``, else 120)."""
    path = Path(path)
    require_file(path)
    if path.suffix.lower() in NPZ_SUFFIXES:
        poses, fields = _read_official(path)
    else:
        poses, fields = read_table(path, columns=66, key="poses"), {}
    source_fps = fps if fps is not None else fields.get("fps", AMASS_DEFAULT_SOURCE_FPS)
    problem = capture_fps_problem(source_fps)
    if problem is not None:
        given = "the source rate given" if fps is not None else "mocap_framerate"
        raise InputError(f"{path}: {given}: {problem}")
    return poses, fields, float(source_fps)


def read_amass(path: str | Path, *, fps: float | None = None, target_fps: float | None = AMASS_FPS) -> Motion:
    """Read an AMASS file → :class:`Motion` (T', 24, 3) on the ``smpl`` skeleton at ``target_fps``.

    ``fps``: the source frame rate; None takes the file's ``mocap_framerate`` and, where the file
    has none (body66 copies, text), 120. An explicit value overrides the file's field.
    ``target_fps=None`` keeps the source rate. ``meta``: source, source_fps, gender, betas.
    """
    poses, fields, source_fps = _read_poses(path, fps)
    expmap = np.zeros((len(poses), SMPL_NUM_JOINTS, 3), dtype=np.float32)  # hands 22, 23 stay identity
    expmap[:, :BODY_JOINTS] = poses[:, : 3 * BODY_JOINTS].reshape(len(poses), BODY_JOINTS, 3)
    meta = {"source": str(path), "source_fps": source_fps, "source_frames": int(len(poses))}
    meta.update({k: v for k, v in fields.items() if k in ("gender", "betas")})
    motion = Motion(expmap=expmap, trans=fields.get("trans"), fps=source_fps, skeleton="smpl", meta=meta)
    return motion if target_fps is None else resample_motion(motion, target_fps)


def amass_3d_stride(source_fps: float) -> int:
    """Keep every n-th frame: ``int(rate // 25)`` (120 Hz → 4, i.e. 30 fps; 100 Hz → 4, 25 fps; 60 Hz → 2)."""
    # protocol: docs/datasets.md#amass-3d — HisRepItself's and siMLPe's loaders stride by
    # int(mocap_framerate // 25), not to 25 fps
    return max(int(source_fps // 25), 1)


def read_amass_3d(path: str | Path, *, fps: float | None = None) -> Motion:
    """Read an AMASS file as the 3D-joint protocols do → :class:`Motion` (T', 22, 3) on ``smpl_p3d0``
    (docs/datasets.md#amass-3d).

    Every :func:`amass_3d_stride`-th frame of the 22 body joints; ``fps`` as :func:`read_amass`.
    ``meta["source_frames"]`` is the raw length (the protocol skips files shorter than 75 raw frames).
    """
    poses, fields, source_fps = _read_poses(path, fps)
    stride = amass_3d_stride(source_fps)
    body = poses[::stride, : 3 * BODY_JOINTS].reshape(-1, BODY_JOINTS, 3)
    trans = fields.get("trans")
    meta = {"source": str(path), "source_fps": source_fps, "source_frames": int(len(poses)), "stride": stride}
    # protocol: docs/datasets.md#amass-3d — the store is labelled 30 fps whatever the stride gives
    # (a 100 Hz file is 25 fps)
    return Motion(
        expmap=body, trans=None if trans is None else trans[::stride], fps=AMASS_3D_FPS, skeleton="smpl_p3d0", meta=meta
    )


def _read_for_store(path: str | Path, *, source_fps: float | None = None) -> Motion:
    return read_amass(path, fps=source_fps)


def _read_for_3d_store(path: str | Path, *, source_fps: float | None = None) -> Motion:
    return read_amass_3d(path, fps=source_fps)


AMASS = register_dataset(
    Dataset(
        name="amass",
        reader=_read_for_store,
        skeleton="smpl",
        fps=AMASS_FPS,
        source_fps=None,  # each archive's mocap_framerate; AMASS_DEFAULT_SOURCE_FPS where it has none
        layouts=(
            Layout(BODY_JOINTS * 3, key="poses"),
            *(Layout(width, key="poses", suffixes=NPZ_SUFFIXES) for width in _POSE_WIDTHS[1:]),
        ),
        record=lambda motion: {"subject": Path(motion.meta["source"]).parent.name},
        min_frames=AMASS_MIN_FRAMES,
        options=("splits", "source_fps", "train_sets", "validation_sets", "test_sets"),
        description="AMASS for SPL's rotation protocol amass-spl (smpl, 60 fps); for the 3D-joint benchmarks "
        "of HisRepItself/siMLPe: `posecast prepare amass-3d`, its default splits are the papers' lists",
    )
)

AMASS_3D = register_dataset(
    Dataset(
        name="amass-3d",
        reader=_read_for_3d_store,
        skeleton="smpl_p3d0",
        fps=AMASS_3D_FPS,
        source_fps=None,
        suffixes=(*TEXT_SUFFIXES, *NPZ_SUFFIXES),  # amass's files: view/render detect them as amass
        record=lambda motion: {"subject": Path(motion.meta["source"]).parent.name},
        # protocol: docs/datasets.md#amass-3d — files shorter than 75 raw frames are skipped (before the stride)
        min_source_frames=AMASS_3D_MIN_SOURCE_FRAMES,
        subsets=AMASS_3D_SUBSETS,
        options=("source_fps", "train_sets", "validation_sets", "test_sets"),
        description="AMASS for the 3D-joint protocols amass-3d/3dpw-3d of HisRepItself/siMLPe (smpl_p3d0, "
        "int(rate // 25) strides): splits by sub-dataset, the papers' lists by default",
    )
)
