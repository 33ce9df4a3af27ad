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
The result is resampled to 60 fps (``posecast.data.resampling``; SPEC §1).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from posecast.data.datasets import Dataset, Layout, register_dataset
from posecast.data.formats._common import NPZ_SUFFIXES, check_finite, read_table
from posecast.data.motion import Motion
from posecast.data.resampling import resample_motion
from posecast.errors import InputError, require_file
from posecast.fileio import npz_problem

__all__ = [
    "AMASS",
    "AMASS_MIN_FRAMES",
    "AMASS_FPS",
    "AMASS_DEFAULT_SOURCE_FPS",
    "SMPL_NUM_JOINTS",
    "BODY_JOINTS",
    "read_amass",
]

AMASS_FPS = 60.0  # SPEC §1: the protocol's frame rate
AMASS_DEFAULT_SOURCE_FPS = 120.0  # ACCAD's capture rate, for files that do not store one
AMASS_MIN_FRAMES = 180  # protocol: SPEC §1 — SPL drops AMASS sequences shorter than 180 frames at 60 fps
SMPL_NUM_JOINTS = 24
BODY_JOINTS = 22  # SMPL joints 0–21
_POSE_WIDTHS = (66, 72, 156, 165)  # body only, SMPL, SMPL-H, SMPL-X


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


def read_amass(path: str | Path, *, fps: float | None = None, target_fps: float | None = AMASS_FPS) -> Motion:
    """Read an AMASS file → :class:`Motion` (T', 24, 3) on the ``smpl`` skeleton at ``target_fps``.

    ``fps``: the source frame rate; None takes the file's ``mocap_framerate`` and, where the file
    has none (body66 copies, text), 120. An explicit value overrides the file's field.
    ``target_fps=None`` keeps the source rate. ``meta``: source, source_fps, gender, betas.
    """
    path = Path(path)
    require_file(path)
    if path.suffix.lower() in NPZ_SUFFIXES:
        poses, fields = _read_official(path)
    else:
        poses, fields = read_table(path, columns=66, key="poses"), {}
    source_fps = fps if fps is not None else fields.get("fps", AMASS_DEFAULT_SOURCE_FPS)
    if not np.isfinite(source_fps) or source_fps <= 0:
        raise InputError(f"{path}: invalid frame rate {source_fps}")
    expmap = np.zeros((len(poses), SMPL_NUM_JOINTS, 3), dtype=np.float32)  # hands 22, 23 stay identity
    expmap[:, :BODY_JOINTS] = poses[:, : 3 * BODY_JOINTS].reshape(len(poses), BODY_JOINTS, 3)
    meta = {"source": str(path), "source_fps": float(source_fps), "source_frames": int(len(poses))}
    meta.update({k: v for k, v in fields.items() if k in ("gender", "betas")})
    motion = Motion(expmap=expmap, trans=fields.get("trans"), fps=source_fps, skeleton="smpl", meta=meta)
    return motion if target_fps is None else resample_motion(motion, target_fps)


def _read_for_store(path: str | Path, *, source_fps: float | None = None) -> Motion:
    return read_amass(path, fps=source_fps)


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
        options=("splits", "source_fps"),
        description="AMASS SMPL(-H/-X) axis-angle archives or body-only copies",
    )
)
