"""The prepared training store: every frame of a dataset in one memory-mapped array.

Folder layout (``FORMAT_VERSION`` 1)
------------------------------------
- ``poses.npy``  (F, J, 3) float32: local axis-angle of all sequences, concatenated (or joint positions:
  ``pose_values``).
- ``trans.npy``  (F, 3) float32 root positions, only where some sequence has them (zeros for
  the sequences that do not; their record says ``has_trans: false``).
- ``index.json`` top level: ``format_version, dataset, skeleton, fps, num_frames, num_joints,
  split_aliases, pose_values`` and ``sequences``: one record per sequence with ``name, split, start, length,
  action, subject, subaction, source, has_trans`` (``start`` is the first row in ``poses.npy``) and
  what the reader did to the file's frames (``SOURCE_FIELDS``, null where the reader does not say):
  ``source_fps`` (the file's rate, or the default or override used), ``source_frames`` (its raw frame
  count), ``stride`` (every n-th frame kept; null where frames were interpolated). Stores written
  before these fields read them as None.

``pose_values`` says what ``poses.npy`` holds: ``"expmap"`` (the rotation datasets), or ``"positions"`` —
joint positions in metres (F, J, 3), world frame, the root not subtracted (``posecast prepare humaneva``,
``h36m-positions``: the stochastic benchmark). A store without the field (written before it) holds exp-maps.
Every reader of exp-maps calls :meth:`MotionStore.require_expmap`, so a positions store is refused in one line
rather than read as rotations.

Stores whose skeleton is no preset (``posecast prepare bvh``) also hold ``skeleton_spec``: the
skeleton itself (:meth:`~posecast.skeleton.Skeleton.to_dict`: names, parents, offsets in thigh
units, major joints, composition), and ``info``: free-form facts of the conversion (the unit
length and the file it was measured on). :meth:`MotionStore.skeleton_object` builds the skeleton of any
store. Older stores without these keys read as before (format version 1 still).

``split_aliases`` maps a split that has no sequences of its own to the one it reuses: H3.6M
validates on its test subject 5 (docs/datasets.md#h36m), so it holds ``{"validation": "test"}``.

Writing is atomic: :class:`StoreWriter` fills a temporary sibling folder and renames it into
place on :meth:`~StoreWriter.commit`; an error or an exception leaves any existing store intact.
"""

from __future__ import annotations

import contextlib
import json
import os
import shutil
import stat
import struct
import tempfile
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from posecast.data.motion import POSE_VALUES, Motion
from posecast.errors import InputError
from posecast.fileio import check_writable, clean_temp_files, current_umask, exclusive_lock, os_reason
from posecast.skeleton import Skeleton, resolve_skeleton, skeleton_from_dict

__all__ = [
    "FORMAT_VERSION",
    "POSE_VALUES",
    "SOURCE_FIELDS",
    "SPLITS",
    "SequenceRecord",
    "MotionStore",
    "StoreWriter",
    "source_fields",
]

FORMAT_VERSION = 1
SPLITS = ("train", "validation", "test")
_HEADER_BYTES = 128  # fixed .npy header size, so the shape can be written after streaming the data
#: the facts of a sequence's source file a reader puts in ``Motion.meta`` and the store records as they are
SOURCE_FIELDS = {"source_fps": float, "stride": int, "source_frames": int}


def source_fields(meta: dict) -> dict:
    """``{source_fps, stride, source_frames}`` of a motion's ``meta`` (None where the reader does not say)."""
    return {key: None if meta.get(key) is None else kind(meta[key]) for key, kind in SOURCE_FIELDS.items()}


@dataclass(frozen=True)
class SequenceRecord:
    """One sequence of a store. ``id`` is its position in ``index.json``; ``start``/``length`` in frames."""

    id: int
    name: str
    split: str
    start: int
    length: int
    action: str | None = None
    subject: str | int | None = None
    subaction: int | None = None
    source: str | None = None
    has_trans: bool = False
    source_fps: float | None = None  # the source file's frame rate
    stride: int | None = None  # every stride-th source frame is stored (None: interpolated, or not known)
    source_frames: int | None = None  # the source file's frame count


class MotionStore:
    """A prepared store opened read-only; ``poses`` and ``trans`` are memory maps."""

    def __init__(self, path: Path, index: dict, poses: np.ndarray, trans: np.ndarray | None):
        self.path = path
        self.index = index
        self.dataset: str = index["dataset"]
        self.skeleton: str = index["skeleton"]
        self.fps: float = float(index["fps"])
        self.split_aliases: dict[str, str] = dict(index.get("split_aliases", {}))
        #: what ``poses.npy`` holds (:data:`POSE_VALUES`): ``"expmap"``, or ``"positions"`` in metres
        self.pose_values: str = index.get("pose_values", "expmap")
        self.records: tuple[SequenceRecord, ...] = tuple(
            SequenceRecord(id=i, **{k: v for k, v in rec.items() if k != "id"})
            for i, rec in enumerate(index["sequences"])
        )
        self.all_poses = poses  # (F, J, 3)
        self.all_trans = trans  # (F, 3) or None
        self._starts = np.array([r.start for r in self.records], dtype=np.int64)
        self._lengths = np.array([r.length for r in self.records], dtype=np.int64)
        self._skeleton: Skeleton | None = None

    @classmethod
    def open(cls, path: str | Path) -> MotionStore:
        """Memory-map the store at ``path``; raises :class:`InputError` if it is missing or inconsistent."""
        path = Path(path)
        index_file = path / "index.json"
        if not index_file.is_file():
            raise InputError(f"{path}: not a prepared store (no index.json); run `posecast prepare` first")
        try:
            index = json.loads(index_file.read_text())
        except (json.JSONDecodeError, UnicodeDecodeError) as err:
            raise InputError(f"{index_file}: invalid JSON: {err}") from None
        if not isinstance(index, dict):
            raise InputError(f"{index_file}: not a store index (a JSON {type(index).__name__}, not an object)")
        if index.get("format_version") != FORMAT_VERSION:
            raise InputError(
                f"{index_file}: store format {index.get('format_version')} is not {FORMAT_VERSION}; prepare it again"
            )
        _check_index(index, index_file)
        poses = _map_array(path / "poses.npy")
        trans = _map_array(path / "trans.npy") if (path / "trans.npy").is_file() else None
        _check_arrays(path, index, poses, trans)
        return cls(path, index, poses, trans)

    # --- queries ---------------------------------------------------------------------------
    @property
    def holds_positions(self) -> bool:
        """True where ``poses.npy`` holds joint positions in metres (``pose_values`` ``"positions"``)."""
        return self.pose_values == "positions"

    def require_expmap(self, reader: str) -> None:
        """Refuse a positions store in one line, for a ``reader`` of exp-maps (``"protocol h36m-256"``)."""
        if self.holds_positions:
            raise InputError(
                f"{self.path}: holds joint positions in metres (a `posecast prepare {self.dataset}` store), "
                f"not the exp-maps {reader} reads"
            )

    @property
    def info(self) -> dict:
        """Facts of the conversion recorded by ``posecast prepare`` (empty for most datasets)."""
        return dict(self.index.get("info", {}))

    def skeleton_object(self) -> Skeleton:
        """The store's :class:`Skeleton`: the one it records (``skeleton_spec``), else the preset it names."""
        if self._skeleton is None:
            spec = self.index.get("skeleton_spec")
            if spec is not None:
                where = self.path / "index.json"
                skel = skeleton_from_dict(spec, where=str(where))
                repeated = sorted({n for n in skel.joint_names if skel.joint_names.count(n) > 1})
                if repeated:
                    raise InputError(
                        f"{where}: skeleton_spec names joint(s) {repeated} more than once; the store is damaged"
                    )
                if not np.isfinite(np.asarray(skel.offsets, dtype=np.float64)).all():
                    raise InputError(f"{where}: skeleton_spec offsets hold NaN or Inf; the store is damaged")
                if len(skel.joint_names) != self.num_joints:
                    raise InputError(
                        f"{where}: skeleton_spec has {len(skel.joint_names)} joints, poses.npy {self.num_joints}"
                    )
                self._skeleton = skel
            else:
                try:
                    self._skeleton = resolve_skeleton(self.skeleton)
                except InputError as err:
                    raise InputError(f"{self.path}: {err}") from None
        return self._skeleton

    @property
    def num_joints(self) -> int:
        return int(self.all_poses.shape[1])

    @property
    def lengths(self) -> np.ndarray:
        """(S,) int64 frame counts of all sequences, by record id."""
        return self._lengths.copy()

    def sequences(self, split: str | None = None) -> list[SequenceRecord]:
        """Records of ``split`` (``train`` | ``validation`` | ``test``; aliases applied), or all for None."""
        if split is None:
            return list(self.records)
        if split not in SPLITS:
            raise ValueError(f"unknown split {split!r}; expected one of {SPLITS}")
        label = self.split_aliases.get(split, split)
        return [r for r in self.records if r.split == label]

    def _record(self, record: SequenceRecord | int) -> SequenceRecord:
        return self.records[record if isinstance(record, (int, np.integer)) else record.id]

    def poses(self, record: SequenceRecord | int) -> np.ndarray:
        """(T, J, 3) read-only view of one sequence's poses."""
        r = self._record(record)
        return self.all_poses[r.start : r.start + r.length]

    def trans(self, record: SequenceRecord | int) -> np.ndarray | None:
        """(T, 3) view of one sequence's root positions, None where it has none."""
        r = self._record(record)
        if self.all_trans is None or not r.has_trans:
            return None
        return self.all_trans[r.start : r.start + r.length]

    def gather(
        self, seq_ids: Sequence[int] | Sequence[SequenceRecord] | np.ndarray, starts: np.ndarray, length: int
    ) -> np.ndarray:
        """Windows ``poses(seq_ids[n])[starts[n] : starts[n] + length]`` → (N, length, J, 3) float32.

        ``starts`` are relative to each sequence. One fancy-indexing read of the flat array
        (``offset + starts[:, None] + arange(length)``); raises ValueError for a window that
        leaves its sequence.
        """
        if _is_record_list(seq_ids):
            seq_ids = [r.id for r in seq_ids]
        ids = np.asarray(seq_ids, dtype=np.int64)
        starts = np.asarray(starts, dtype=np.int64)
        if ids.shape != starts.shape or ids.ndim != 1:
            raise ValueError(f"seq_ids and starts must be matching 1-D arrays, got {ids.shape} and {starts.shape}")
        if len(ids) and (ids.min() < 0 or ids.max() >= len(self.records)):
            raise ValueError(f"sequence ids must lie in [0, {len(self.records)})")
        bad = (starts < 0) | (starts + length > self._lengths[ids])
        if bad.any():
            n = int(np.argmax(bad))
            raise ValueError(
                f"window {n} ({starts[n]}..{starts[n] + length}) leaves sequence {ids[n]} "
                f"of length {self._lengths[ids[n]]}"
            )
        rows = (self._starts[ids] + starts)[:, None] + np.arange(length, dtype=np.int64)  # (N, length)
        return np.asarray(self.all_poses[rows], dtype=np.float32)

    def __len__(self) -> int:
        return len(self.records)

    def __repr__(self) -> str:
        counts = {s: len(self.sequences(s)) for s in SPLITS}
        return (
            f"MotionStore({str(self.path)!r}, dataset={self.dataset!r}, skeleton={self.skeleton!r}, "
            f"fps={self.fps:g}, sequences={counts})"
        )


def _map_array(file: Path) -> np.ndarray:
    try:
        return np.load(file, mmap_mode="r", allow_pickle=False)
    except (OSError, ValueError, EOFError) as err:  # missing, truncated (mmap longer than the file), not .npy
        raise InputError(
            f"{file}: cannot map the store array ({err}); the store is damaged (prepare it again)"
        ) from None


_RECORD_KEYS = {f for f in SequenceRecord.__dataclass_fields__ if f != "id"}


def _check_index(index: dict, where: Path) -> None:
    """The types and ranges of ``index.json``, so a damaged store fails on open, naming what is wrong."""

    def need(ok: bool, message: str) -> None:
        if not ok:
            raise InputError(f"{where}: {message}; the store is damaged (prepare it again)")

    for key, kind in (
        ("dataset", str),
        ("skeleton", str),
        ("fps", (int, float)),
        ("num_frames", int),
        ("sequences", list),
    ):
        need(key in index, f"no {key!r} entry")
        need(
            isinstance(index[key], kind) and not isinstance(index[key], bool),
            f"{key!r} has the wrong type ({index[key]!r:.60})",
        )
    need(np.isfinite(index["fps"]) and index["fps"] > 0, f"'fps' must be a positive number, got {index['fps']}")
    need(index["num_frames"] >= 0, f"'num_frames' must not be negative, got {index['num_frames']}")
    aliases = index.get("split_aliases", {})
    need(
        isinstance(aliases, dict) and all(isinstance(k, str) and v in SPLITS for k, v in aliases.items()),
        f"'split_aliases' must map split names to splits, got {aliases!r:.80}",
    )
    need(
        index.get("pose_values", "expmap") in POSE_VALUES,
        f"'pose_values' must be one of {list(POSE_VALUES)}, got {index.get('pose_values')!r:.40}",
    )
    frames = index["num_frames"]
    for i, rec in enumerate(index["sequences"]):
        need(isinstance(rec, dict), f"sequence {i} is not an object")
        unknown = set(rec) - _RECORD_KEYS - {"id"}
        need(not unknown, f"sequence {i} has unknown fields {sorted(unknown)}")
        need(isinstance(rec.get("name"), str), f"sequence {i} has no name")
        need(
            rec.get("split") in SPLITS, f"sequence {i} ({rec['name']}): split {rec.get('split')!r} is none of {SPLITS}"
        )
        start, length = rec.get("start"), rec.get("length")
        need(
            all(isinstance(v, int) and not isinstance(v, bool) for v in (start, length)),
            f"sequence {i} ({rec['name']}): start and length must be integers, got {start!r} and {length!r}",
        )
        need(length >= 1, f"sequence {i} ({rec['name']}): an empty sequence (length {length}); a sequence needs frames")
        need(
            start >= 0 and start + length <= frames,
            f"sequence {i} ({rec['name']}): frames {start}..{start + length} "
            f"lie outside the {frames} frames of poses.npy",
        )
        need(
            isinstance(rec.get("has_trans", False), bool),
            f"sequence {i} ({rec['name']}): has_trans must be true or false",
        )
        for key, kind in SOURCE_FIELDS.items():
            value = rec.get(key)
            need(
                value is None
                or (
                    isinstance(value, (int, kind)) and not isinstance(value, bool) and np.isfinite(value) and value > 0
                ),
                f"sequence {i} ({rec['name']}): {key} must be a positive {kind.__name__} or null, got {value!r:.40}",
            )


def _check_arrays(path: Path, index: dict, poses: np.ndarray, trans: np.ndarray | None) -> None:
    """Shapes and dtypes against ``index.json``, and every value finite (one pass over the maps)."""
    where = path / "poses.npy"
    if poses.ndim != 3 or poses.shape[0] != index["num_frames"] or poses.shape[2] != 3:
        raise InputError(f"{where}: shape {poses.shape} does not match index.json ({index['num_frames']} frames)")
    if "num_joints" in index and poses.shape[1] != index["num_joints"]:
        raise InputError(f"{where}: {poses.shape[1]} joints, index.json says {index['num_joints']}")
    if poses.dtype.kind != "f":
        raise InputError(f"{where}: {poses.dtype} values, a store holds floating-point poses; prepare it again")
    if trans is not None and (trans.shape != (poses.shape[0], 3) or trans.dtype.kind != "f"):
        raise InputError(
            f"{path / 'trans.npy'}: shape {trans.shape} {trans.dtype}, expected ({poses.shape[0]}, 3) floats"
        )
    for name, array in (("poses.npy", poses), ("trans.npy", trans)):
        if array is None:
            continue
        step = max(1, (1 << 22) // max(1, int(np.prod(array.shape[1:]))))  # about 16 MB a chunk
        for begin, chunk in _read_chunks(path / name, array, step):
            if not np.isfinite(chunk).all():
                bad_rows = ~np.isfinite(chunk.reshape(len(chunk), -1)).all(axis=1)
                frame = begin + int(np.argmax(bad_rows))
                raise InputError(
                    f"{path / name}: NaN or Inf values (first at frame {frame}); "
                    "the store is damaged (prepare it again)"
                )


def _read_chunks(file: Path, array: np.ndarray, step: int):
    """``(first row, rows)`` of a mapped ``.npy`` array, ``step`` rows at a time, read from the file into one
    buffer rather than through the mapping: touching every page of the map would keep the whole file in
    the process's memory (a command reads only its split's frames)."""
    offset = getattr(array, "offset", None)
    if offset is None or not array.flags.c_contiguous or array.dtype.byteorder not in "=|":
        for begin in range(0, len(array), step):
            yield begin, np.asarray(array[begin : begin + step])
        return
    buffer = np.empty((step, *array.shape[1:]), dtype=array.dtype)
    with open(file, "rb") as f:
        f.seek(offset)
        for begin in range(0, len(array), step):
            chunk = buffer[: min(step, len(array) - begin)]
            if f.readinto(memoryview(chunk).cast("B")) != chunk.nbytes:
                raise InputError(f"{file}: shorter than its header says; the store is damaged (prepare it again)")
            yield begin, chunk


def _is_record_list(values) -> bool:
    return isinstance(values, (list, tuple)) and len(values) > 0 and isinstance(values[0], SequenceRecord)


def _npy_header(shape: tuple[int, ...], dtype: np.dtype) -> bytes:
    """A version-1.0 ``.npy`` header padded to exactly ``_HEADER_BYTES`` (the format allows padding)."""
    text = repr({"descr": np.lib.format.dtype_to_descr(np.dtype(dtype)), "fortran_order": False, "shape": tuple(shape)})
    body = text.encode("latin1")
    pad = _HEADER_BYTES - 10 - len(body) - 1
    if pad < 0:
        raise ValueError(f"shape {shape} too long for the fixed npy header")
    return b"\x93NUMPY\x01\x00" + struct.pack("<H", _HEADER_BYTES - 10) + body + b" " * pad + b"\n"


class StoreWriter:
    """Stream motions into a new store; nothing appears at ``out_dir`` until :meth:`commit`.

    Use as a context manager: leaving the block with an exception removes the temporary folder,
    leaving the block normally commits. ``out_dir`` may be an existing store (it is replaced
    only after the new one is complete) but not another non-empty folder. ``skeleton``: a preset
    name, or a :class:`Skeleton` recorded in full (``skeleton_spec``); ``info``: facts for ``index.json``;
    ``pose_values``: what every added motion holds (``Motion.values``).
    """

    def __init__(
        self,
        out_dir: str | Path,
        *,
        dataset: str,
        skeleton: str | Skeleton,
        fps: float,
        split_aliases: dict[str, str] | None = None,
        info: dict | None = None,
        pose_values: str = "expmap",
    ):
        if pose_values not in POSE_VALUES:
            raise ValueError(f"pose_values must be one of {POSE_VALUES}, got {pose_values!r}")
        self.out_dir = Path(out_dir)
        if self.out_dir.exists() and not self.out_dir.is_dir():
            raise InputError(f"{self.out_dir}: exists and is not a folder")
        if self.out_dir.exists() and not (self.out_dir / "index.json").is_file() and any(self.out_dir.iterdir()):
            raise InputError(
                f"{self.out_dir}: exists, is not empty and is not a posecast store; refusing to replace it"
            )
        check_writable(self.out_dir, folder=True, what="store")
        # One writer a store: .<name>.lock beside it (the store folder itself is renamed on commit).
        self._lock = exclusive_lock(self.out_dir.parent / f".{self.out_dir.name}.lock", what=f"store {self.out_dir}")
        self._lock.__enter__()
        self._done = False
        try:
            self._recover_leftovers()
            self._tmp = Path(tempfile.mkdtemp(prefix=f".{self.out_dir.name}.tmp-", dir=self.out_dir.parent))
            os.chmod(self._tmp, 0o777 & ~current_umask())  # mkdtemp makes it private; a store is an ordinary folder
        except OSError as err:
            self._release()
            raise InputError(f"{self.out_dir}: cannot write the store ({os_reason(err)})") from None
        self._meta = {
            "dataset": dataset,
            "skeleton": skeleton,
            "fps": float(fps),
            "split_aliases": dict(split_aliases or {}),
            "pose_values": pose_values,
        }
        self._skeleton = skeleton if isinstance(skeleton, Skeleton) else None
        if self._skeleton is not None:
            # A skeleton that is no preset travels with the store (index.json "skeleton_spec").
            self._meta.update(skeleton=skeleton.name, skeleton_spec=skeleton.to_dict())
        self.info: dict = dict(info or {})  # written on commit, so facts learnt while adding count too
        self._records: list[dict] = []
        self._frames = 0
        self._joints: int | None = None
        with self._writing():
            # open until commit or abort, which close them: no context manager can span that
            self._poses = open(self._tmp / "poses.npy", "wb")  # noqa: SIM115
            self._trans = open(self._tmp / "trans.npy", "wb")  # noqa: SIM115
            for f in (self._poses, self._trans):
                f.write(b"\0" * _HEADER_BYTES)  # placeholder, the real header is written on commit

    def _recover_leftovers(self) -> None:
        """Under the lock: what a killed writer left beside the store. A store moved aside but never
        replaced (killed between the two renames of :meth:`_replace`) comes back; the rest goes."""
        old = sorted(self.out_dir.parent.glob(f".{self.out_dir.name}.old-*"))
        if old and not self.out_dir.exists() and (old[-1] / "index.json").is_file():
            os.replace(old[-1], self.out_dir)
        clean_temp_files(self.out_dir.parent, patterns=(f".{self.out_dir.name}.tmp-*", f".{self.out_dir.name}.old-*"))

    @contextlib.contextmanager
    def _writing(self):
        """A failing write (a full disk) aborts the store and is reported with its path."""
        try:
            yield
        except OSError as err:
            self.abort()
            raise InputError(
                f"{self.out_dir}: cannot write the store ({os_reason(err)}); any earlier store is kept"
            ) from None

    def _release(self) -> None:
        if self._lock is not None:
            self._lock.__exit__(None, None, None)
            self._lock = None

    def add(
        self,
        motion: Motion,
        *,
        name: str,
        split: str,
        action: str | None = None,
        subject: str | int | None = None,
        subaction: int | None = None,
        source: str | None = None,
    ) -> None:
        """Append one sequence (its fps must equal the store's); its record copies the source facts of
        ``motion.meta`` (:data:`SOURCE_FIELDS`)."""
        if split not in SPLITS:
            raise ValueError(f"unknown split {split!r}; expected one of {SPLITS}")
        if motion.values != self._meta["pose_values"]:
            raise ValueError(f"{name}: a motion of {motion.values}, the store holds {self._meta['pose_values']}")
        if abs(motion.fps - self._meta["fps"]) > 1e-6:
            raise ValueError(f"{name}: motion at {motion.fps:g} fps, store at {self._meta['fps']:g} fps")
        if motion.num_frames < 1:
            raise InputError(f"{source or name}: an empty sequence (0 frames); a store holds sequences with frames")
        if self._skeleton is not None and motion.num_joints != self._skeleton.num_joints:
            raise InputError(
                f"{source or name}: {motion.num_joints} joints, the store's skeleton has {self._skeleton.num_joints}"
            )
        if self._joints is None:
            self._joints = motion.num_joints
        elif motion.num_joints != self._joints:
            raise InputError(f"{source or name}: {motion.num_joints} joints, the other sequences have {self._joints}")
        with self._writing():
            self._poses.write(np.ascontiguousarray(motion.expmap, dtype="<f4").tobytes())
            trans = motion.trans if motion.trans is not None else np.zeros((motion.num_frames, 3), np.float32)
            self._trans.write(np.ascontiguousarray(trans, dtype="<f4").tobytes())
        self._records.append(
            {
                "name": name,
                "split": split,
                "start": self._frames,
                "length": motion.num_frames,
                "action": action,
                "subject": subject,
                "subaction": subaction,
                "source": source,
                "has_trans": motion.trans is not None,
                **source_fields(motion.meta),
            }
        )
        self._frames += motion.num_frames

    @property
    def num_sequences(self) -> int:
        return len(self._records)

    def commit(self) -> Path:
        """Finish the arrays and index, then move the folder into place (replacing an old store)."""
        if self._done:
            return self.out_dir
        if not self._records:
            self.abort()
            raise InputError(f"{self.out_dir}: no sequences to write")
        joints = int(self._joints)
        with self._writing():
            for f, shape in ((self._poses, (self._frames, joints, 3)), (self._trans, (self._frames, 3))):
                f.seek(0)
                f.write(_npy_header(shape, np.dtype("<f4")))
                f.flush()
                os.fsync(f.fileno())
                f.close()
            if not any(r["has_trans"] for r in self._records):
                (self._tmp / "trans.npy").unlink()
            info = {"info": self.info} if self.info else {}
            index = {
                "format_version": FORMAT_VERSION,
                **self._meta,
                **info,
                "num_frames": self._frames,
                "num_joints": joints,
                "sequences": self._records,
            }
            (self._tmp / "index.json").write_text(json.dumps(index, indent=1))
            self._keep_modes()
            self._replace()
        self._done = True
        self._release()
        return self.out_dir

    def _keep_modes(self) -> None:
        """A store prepared again keeps the modes of the one it replaces (a private 700/600 store stays private)."""
        if not self.out_dir.is_dir():
            return
        os.chmod(self._tmp, stat.S_IMODE(self.out_dir.stat().st_mode))
        for new in self._tmp.iterdir():
            old = self.out_dir / new.name
            if old.is_file():
                os.chmod(new, stat.S_IMODE(old.stat().st_mode))

    def _replace(self) -> None:
        # Two renames: the old store moves aside only once the new one is complete, and is
        # deleted only after the new one is in place.
        old = None
        if self.out_dir.exists():
            old = Path(tempfile.mkdtemp(prefix=f".{self.out_dir.name}.old-", dir=self.out_dir.parent))
            os.rmdir(old)
            os.replace(self.out_dir, old)
        try:
            os.replace(self._tmp, self.out_dir)
        except OSError:
            if old is not None:
                os.replace(old, self.out_dir)
            raise
        if old is not None:
            shutil.rmtree(old, ignore_errors=True)

    def abort(self) -> None:
        """Drop the temporary folder; any existing store stays as it was."""
        for f in (getattr(self, "_poses", None), getattr(self, "_trans", None)):
            if f is not None and not f.closed:
                f.close()
        shutil.rmtree(self._tmp, ignore_errors=True)
        self._done = True
        self._release()

    def __enter__(self) -> StoreWriter:
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        if exc_type is not None:
            self.abort()
        elif not self._done:
            self.commit()
