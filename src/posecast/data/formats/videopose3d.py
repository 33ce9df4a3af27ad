"""VideoPose3D's 3D joint positions (Pavllo et al. 2019), read as the stochastic benchmark (DLow, GSPS, STARS) does.

File layout
-----------
- ``data_3d_humaneva15.npz`` (HumanEva-I) and ``data_3d_h36m.npz`` (Human3.6M): one member,
  ``positions_3d``, a 0-d object array whose pickle holds a dict ``{subject: {sequence: (T, J, 3) float32}}``
  — joint positions in metres, world frame, z up, the root not subtracted; J = 15 (HumanEva-I's evaluation
  skeleton) or 32 (Human3.6M's mocap tree). Subjects and sequences are in the order the converter wrote them.
- HumanEva-I: subjects ``Train/S1–S3`` and ``Validate/S1–S3``, sequences ``"<Action> 1 chunkN"`` (a take split
  where mocap is missing), 60 Hz. Human3.6M: subjects ``S1 … S11``, sequences ``"<Action>[ N]"``, 50 Hz.

A pickle can run code when it is loaded, so the member is read by :func:`posecast.fileio.load_npz_pickle`,
which builds numpy arrays in plain dicts and nothing else: any other global the file names is refused with an
:class:`InputError` naming the file, before anything runs.

Each sequence becomes one store sequence of joint positions (``Motion.values`` ``"positions"``; the store's
``pose_values``): HumanEva-I keeps all 15 joints on ``humaneva15``, Human3.6M the 17 of ``h36m17``
(``Skeleton.subset_joints``). The store keeps the file's order (subjects, then sequences), which numbers the
benchmark's windows. The splits, the sequences the protocol leaves out and the shortest sequence kept are
:class:`PositionsFile` fields (docs/protocols/stochastic.md).
"""

from __future__ import annotations

import functools
import hashlib
import time
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from posecast.data.datasets import Dataset, register_dataset
from posecast.data.formats._common import check_finite
from posecast.data.motion import Motion
from posecast.data.prepare import PrepareReport
from posecast.data.store import StoreWriter
from posecast.errors import InputError
from posecast.fileio import load_npz_pickle
from posecast.skeleton import get_skeleton

__all__ = [
    "HUMANEVA",
    "H36M_POSITIONS",
    "HUMANEVA_FILE",
    "H36M_POSITIONS_FILE",
    "PositionsFile",
    "read_positions_3d",
    "read_positions_motions",
    "prepare_positions",
]

_KEY = "positions_3d"


@dataclass(frozen=True)
class PositionsFile:
    """What differs between VideoPose3D's two files, and the protocol's use of each.

    ``joints``: joints a frame in the file; ``skeleton``: the preset of the kept joints (its
    ``subset_joints``, else every joint); ``splits``: ``{subject: split}`` (other subjects are left out);
    ``excluded``: ``{subject: sequences}`` the protocol leaves out; ``min_frames``: shorter sequences are
    dropped; ``known_sha256``: ``{sha256: what the file is}``, the files the benchmark was checked on.
    """

    dataset: str
    file_name: str
    joints: int
    skeleton: str
    fps: float
    splits: Mapping[str, str]
    excluded: Mapping[str, tuple[str, ...]] = field(default_factory=dict)
    min_frames: int = 0
    known_sha256: Mapping[str, str] = field(default_factory=dict)

    @property
    def kept_joints(self) -> tuple[int, ...]:
        """The file's joints the store keeps, in the skeleton's order."""
        skeleton = get_skeleton(self.skeleton)
        return skeleton.subset_joints or tuple(range(skeleton.num_joints))


HUMANEVA_FILE = PositionsFile(
    dataset="humaneva",
    file_name="data_3d_humaneva15.npz",
    joints=15,
    skeleton="humaneva15",
    fps=60.0,
    splits={f"{part}/S{k}": split for part, split in (("Train", "train"), ("Validate", "test")) for k in (1, 2, 3)},
    # protocol: docs/protocols/stochastic.md — DLow's loader drops these takes ("wrong head position")
    excluded={"Train/S3": ("Walking 1 chunk0", "Walking 1 chunk2"), "Validate/S3": ("Walking 1 chunk4",)},
    min_frames=15 + 60,  # protocol: docs/protocols/stochastic.md — shorter than t_his + t_pred: no window
    known_sha256={
        "af6c5e7dbfab218d709c9124fcc2e17cbf43854a1696b66e9dfb71dc3ad53046": "VideoPose3D's data_3d_humaneva15.npz "
        "(77 chunks, 9,577 frames), the file the benchmark's numbers were checked on"
    },
)

H36M_POSITIONS_FILE = PositionsFile(
    dataset="h36m-positions",
    file_name="data_3d_h36m.npz",
    joints=32,
    skeleton="h36m17",
    fps=50.0,  # protocol: docs/protocols/stochastic.md — 50 Hz, no downsampling
    splits={**{f"S{k}": "train" for k in (1, 5, 6, 7, 8)}, **{f"S{k}": "test" for k in (9, 11)}},
    min_frames=25 + 100,  # t_his + t_pred: no sequence of the file is that short
)


def read_positions_3d(path: str | Path, *, joints: int) -> dict[str, dict[str, np.ndarray]]:
    """The ``{subject: {sequence: (T, joints, 3) float32}}`` dict of a VideoPose3D ``data_3d_*.npz``, checked.

    The file's order is kept. A missing file, no npz, no ``positions_3d``, a pickle naming anything but numpy
    arrays, another layout, a wrong shape or NaN values: an :class:`InputError` (one line naming the file).
    """
    path = Path(path)
    found = load_npz_pickle(path, _KEY)
    data = found.item() if found.shape == () else None
    if not isinstance(data, dict) or not data:
        kind = type(data).__name__ if data is not None else f"an object array of shape {found.shape}"
        raise InputError(f"{path}: {_KEY!r} must pickle a non-empty dict {{subject: {{sequence: array}}}}, got {kind}")
    out: dict[str, dict[str, np.ndarray]] = {}
    for subject, sequences in data.items():
        if not isinstance(subject, str) or not isinstance(sequences, dict):
            raise InputError(f"{path}: subject {subject!r} must map sequence names to arrays, got {type(sequences)}")
        out[subject] = {}
        for name, poses in sequences.items():
            where = f"{path} ({subject}/{name})"
            if not isinstance(name, str) or not isinstance(poses, np.ndarray):
                raise InputError(f"{where}: expected a sequence name and an array, got {type(poses).__name__}")
            if poses.dtype.kind != "f" or poses.ndim != 3 or poses.shape[1:] != (joints, 3) or len(poses) == 0:
                raise InputError(f"{where}: expected a float array (T, {joints}, 3), got {poses.dtype} {poses.shape}")
            check_finite(poses, where=where)
            out[subject][name] = np.ascontiguousarray(poses, dtype=np.float32)
    return out


def read_positions_motions(path: str | Path, spec: PositionsFile) -> list[Motion]:
    """Every sequence of the file as a positions :class:`Motion` of the kept joints, in the file's order
    (``meta``: ``subject``, ``sequence``, ``action``: the name's first word)."""
    kept = list(spec.kept_joints)
    motions = []
    for subject, sequences in read_positions_3d(path, joints=spec.joints).items():
        for name, poses in sequences.items():
            meta = {
                "source": str(path),
                "subject": subject,
                "sequence": name,
                "action": name.split(" ")[0],
                "source_fps": spec.fps,
                "stride": 1,
                "source_frames": len(poses),
            }
            motions.append(
                Motion(
                    expmap=poses[:, kept],
                    trans=None,
                    fps=spec.fps,
                    skeleton=spec.skeleton,
                    meta=meta,
                    values="positions",
                )
            )
    return motions


def _data_file(raw: str | Path, spec: PositionsFile) -> Path:
    """``raw`` itself if it is a file, else ``raw/<file_name>``."""
    raw = Path(raw)
    if raw.is_file():
        return raw
    if raw.is_dir():
        if (raw / spec.file_name).is_file():
            return raw / spec.file_name
        raise InputError(
            f"{raw}: no {spec.file_name} in this folder (give VideoPose3D's file or the folder holding it)"
        )
    raise InputError(f"{raw}: no such file or folder (VideoPose3D's {spec.file_name})")


def _sha256(path: Path) -> str:
    digest = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def _hash_note(spec: PositionsFile, digest: str) -> str:
    if digest in spec.known_sha256:
        return f"sha256 {digest[:8]}…{digest[-7:]}: {spec.known_sha256[digest]}"
    if not spec.known_sha256:
        return f"sha256 {digest[:8]}…{digest[-7:]} (no hash of this file is known: the window count is the check)"
    return (
        f"sha256 {digest[:8]}…{digest[-7:]} is not the known {spec.file_name} "
        f"({', '.join(k[:8] + '…' for k in spec.known_sha256)}): read anyway; its windows must match the protocol's"
    )


def prepare_positions(
    spec: PositionsFile, raw: str | Path, *, out: str | Path, splits=None, seed: int = 0, progress: bool = True
) -> PrepareReport:
    """VideoPose3D's file (``raw``: the file, or the folder holding ``spec.file_name``) → a positions store.

    One file holds every subject, so this is not the generic loop over files: sequences keep the file's order,
    the subjects of ``spec.splits`` go to their split, ``spec.excluded`` and sequences shorter than
    ``spec.min_frames`` are left out (the report names them), and the report says whether the file's sha256
    is a known one (another hash is read all the same).
    """
    started = time.perf_counter()
    path = _data_file(raw, spec)
    digest = _sha256(path)
    motions = read_positions_motions(path, spec)
    aliases = {"validation": "test"}  # no validation subjects: validate on the test split
    report = PrepareReport(out=Path(out), dataset=spec.dataset, files=1, split_aliases=aliases, fps=spec.fps)
    excluded, other_subjects = [], {}
    info = {"source_file": path.name, "source_sha256": digest}
    with StoreWriter(
        out,
        dataset=spec.dataset,
        skeleton=spec.skeleton,
        fps=spec.fps,
        split_aliases=aliases,
        info=info,
        pose_values="positions",
    ) as writer:
        for motion in motions:
            subject, sequence = motion.meta["subject"], motion.meta["sequence"]
            split = spec.splits.get(subject)
            if split is None:
                other_subjects[subject] = other_subjects.get(subject, 0) + 1
                continue
            if sequence in spec.excluded.get(subject, ()):
                excluded.append(f"{subject}/{sequence}")
                continue
            if motion.num_frames < spec.min_frames:
                report.dropped_short += 1
                continue
            name = f"{subject}/{sequence}"
            writer.add(motion, name=name, split=split, subject=subject, action=motion.meta["action"], source=path.name)
            report.added(motion, split)
        if writer.num_sequences == 0:
            raise InputError(f"{path}: no sequence of the subjects {sorted(spec.splits)} left to write")
    if excluded:
        report.notes.append(f"left out {len(excluded)} sequences the protocol excludes: {', '.join(excluded)}")
    if other_subjects:
        named = ", ".join(f"{s} ({n})" for s, n in other_subjects.items())
        report.notes.append(f"left out the sequences of subjects outside the protocol's splits: {named}")
    report.notes.append(_hash_note(spec, digest))
    report.seconds = time.perf_counter() - started
    return report


def _entry(spec: PositionsFile, description: str) -> Dataset:
    return register_dataset(
        Dataset(
            name=spec.dataset,
            reader=functools.partial(read_positions_motions, spec=spec),
            skeleton=spec.skeleton,
            fps=spec.fps,
            source_fps=spec.fps,
            suffixes=(".npz",),  # not a layout: one file holds every subject, view/render read one motion
            split_aliases={"validation": "test"},
            min_frames=spec.min_frames,
            prepare=functools.partial(prepare_positions, spec),
            description=description,
        )
    )


HUMANEVA = _entry(
    HUMANEVA_FILE,
    "HumanEva-I joint positions of VideoPose3D (data_3d_humaneva15.npz, numpy arrays only) for the stochastic "
    "benchmark of DLow/GSPS/STARS: Train/S1-S3 train, Validate/S1-S3 test, 15 joints in metres",
)
H36M_POSITIONS = _entry(
    H36M_POSITIONS_FILE,
    "Human3.6M joint positions of VideoPose3D (data_3d_h36m.npz, numpy arrays only) for the stochastic benchmark "
    "of DLow/GSPS/STARS: S1, S5-S8 train, S9, S11 test, 17 of the 32 joints in metres",
)
