"""``posecast prepare``: convert a raw dataset folder into a :class:`~posecast.data.store.MotionStore`.

Per dataset (SPEC §1):

- ``h36m``: ``S{subject}/{action}_{sub}.{txt,npz}`` at 25 fps; train subjects 1, 6, 7, 8, 9, 11,
  test subject 5, which is also the validation set (``split_aliases = {"validation": "test"}``).
- ``amass``: any ``*.npz`` (official ``*_poses.npz`` or body66 copies) or 66-column ``*.txt``
  below the raw folder, at 60 fps; sequences shorter than 180 frames at 60 fps are dropped.
  Split: the user's lists (``splits`` folder, see :mod:`posecast.data.splits`); otherwise top
  folders ``train/``, ``validation/`` (or ``val/``) and ``test/`` where present (without a
  validation folder, a deterministic validation part is carved out of train); otherwise a
  deterministic hash split (90 / 5 / 5).
- ``cmu``: ``{train,test}/{action}/{action}_{n}.{txt,npz}``, every 2nd frame (60 fps); the
  folders give the split and, as for H3.6M, validation reuses test. Files outside those two
  folders get the hash split.

- ``bvh``: any ``*.bvh`` below the raw folder (e.g. CMU's BVH conversion), one hierarchy shared by
  all files (a file that differs is refused, naming the first differing joint). The store records
  that skeleton (``skeleton_spec``: offsets in thigh units, see
  :func:`~posecast.data.formats.bvh.dataset_skeleton`) and root positions in the same units.
  Frames are resampled to ``fps`` (default 60: CMU's 120 Hz keeps every 2nd frame). Split as for
  AMASS: the user's lists, else ``train/``/``validation/``/``test/`` top folders, else the hash
  split; where that leaves no validation file, the train file of highest hash validates.

Where a ``.txt`` and its ``.npz`` copy both exist, the original ``.txt`` is read.
"""

from __future__ import annotations

import math
import time
from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path, PurePosixPath

from tqdm import tqdm

from posecast.data.formats import read_amass, read_cmu, read_h36m
from posecast.data.formats.bvh import BvhMotion, dataset_skeleton, hierarchy_difference, read_bvh
from posecast.data.formats.h36m import H36M_TEST_SUBJECTS, H36M_TRAIN_SUBJECTS
from posecast.data.resampling import resample_motion
from posecast.data.splits import SplitLists, carve_validation, hash_fraction, hash_split
from posecast.data.store import StoreWriter
from posecast.errors import InputError

__all__ = [
    "DATASET_NAMES",
    "AMASS_MIN_FRAMES",
    "BVH_DEFAULT_FPS",
    "PrepareReport",
    "find_motion_files",
    "prepare",
    "prepare_bvh",
]

DATASET_NAMES = ("h36m", "amass", "cmu", "bvh")
BVH_DEFAULT_FPS = 60.0
AMASS_MIN_FRAMES = 180  # protocol: SPEC §1 — SPL drops AMASS sequences shorter than 180 frames at 60 fps
_FPS = {"h36m": 25.0, "amass": 60.0, "cmu": 60.0}
_SKELETON = {"h36m": "h36m", "amass": "smpl", "cmu": "cmu"}
_SUFFIX_RANK = {".txt": 0, ".csv": 1, ".npz": 2}  # the original text format first
_BVH_SUFFIX_RANK = {".bvh": 0}
_SKIP_NAMES = {"shape.npz"}  # AMASS per-subject body-shape archives: no motion
_SKIP_PREFIXES = ("readme", "license", "licence")  # documentation shipped beside the data


@dataclass
class PrepareReport:
    """What a prepare run did."""

    out: Path
    dataset: str
    files: int = 0
    sequences: Counter = field(default_factory=Counter)  # split → count
    frames: Counter = field(default_factory=Counter)  # split → frames
    dropped_short: int = 0
    unmatched: int = 0  # AMASS files not in the user's split lists
    split_aliases: dict = field(default_factory=dict)
    notes: list = field(default_factory=list)  # dataset-specific lines (BVH: skeleton, unit, frame rate)
    seconds: float = 0.0

    def lines(self) -> list[str]:
        splits = ", ".join(
            f"{s} = {self.split_aliases[s]}"
            if s in self.split_aliases
            else f"{s} {self.sequences[s]} ({self.frames[s]} frames)"
            for s in ("train", "validation", "test")
        )
        out = [f"{self.dataset}: {self.files} files -> {sum(self.sequences.values())} sequences: {splits}"]
        if self.dropped_short:
            out.append(f"dropped {self.dropped_short} sequences shorter than {AMASS_MIN_FRAMES} frames at 60 fps")
        if self.unmatched:
            out.append(f"left out {self.unmatched} files that match no entry of the split lists")
        out += self.notes
        out.append(f"wrote {self.out} in {self.seconds:.1f} s")
        return out


def find_motion_files(raw: str | Path, *, suffixes: dict[str, int] | None = None) -> list[Path]:
    """Motion files below ``raw`` (``.txt``, ``.csv``, ``.npz``; or the keys of ``suffixes``), sorted.

    Skipped: hidden paths, AMASS ``shape.npz`` files, ``README*`` / ``LICENSE*`` documents.

    Where the same relative path exists with several suffixes, only the original text is kept.
    Raises :class:`InputError` for a missing folder or one without motion files.
    """
    raw = Path(raw)
    rank = _SUFFIX_RANK if suffixes is None else suffixes
    if not raw.is_dir():
        raise InputError(f"{raw}: raw data folder not found")
    chosen: dict[PurePosixPath, Path] = {}
    for path in raw.rglob("*"):
        rel = PurePosixPath(path.relative_to(raw).as_posix())
        if path.suffix.lower() not in rank or path.name in _SKIP_NAMES or path.name.lower().startswith(_SKIP_PREFIXES):
            continue
        if any(p.startswith(".") for p in rel.parts):
            continue
        if not path.is_file():
            continue
        key = rel.with_suffix("")
        if key not in chosen or rank[path.suffix.lower()] < rank[chosen[key].suffix.lower()]:
            chosen[key] = path
    if not chosen:
        raise InputError(f"{raw}: no motion files ({', '.join('*' + k for k in rank)}) found")
    return [chosen[k] for k in sorted(chosen)]


def _h36m_split(subject: int, path: Path) -> str:
    if subject in H36M_TRAIN_SUBJECTS:
        return "train"
    if subject in H36M_TEST_SUBJECTS:
        return "test"
    raise InputError(f"{path}: subject S{subject} is neither a train nor the test subject of SPEC §1")


def prepare(
    dataset: str,
    *,
    raw: str | Path,
    out: str | Path,
    splits: str | Path | None = None,
    seed: int = 0,
    source_fps: float | None = None,
    fps: float | None = None,
    major_joints: Sequence[str] | None = None,
    unit_joint: str | None = None,
    progress: bool = True,
) -> PrepareReport:
    """Convert every motion file below ``raw`` and write the store ``out`` atomically.

    ``splits``: a folder of split lists (AMASS, BVH). ``seed`` salts the hash split.
    ``source_fps``: AMASS source rate for files that store none (default 120).
    BVH only: ``fps`` the store's rate (default 60), ``major_joints`` joint names (default all but
    the root), ``unit_joint`` the knee joint whose OFFSET is the thigh unit (default: found by name).
    Any bad file aborts the run with an :class:`InputError` naming it; ``out`` is then untouched.
    """
    if dataset not in DATASET_NAMES:
        raise InputError(f"unknown dataset {dataset!r}; expected one of {', '.join(DATASET_NAMES)}")
    if splits is not None and dataset not in ("amass", "bvh"):
        raise InputError(f"--splits is for amass and bvh only; {dataset} has fixed splits (SPEC §1)")
    if dataset != "bvh" and (fps is not None or major_joints is not None or unit_joint is not None):
        raise InputError(
            f"--fps, --major-joints and --unit-joint are for bvh only; {dataset} has the protocol's (SPEC §1)"
        )
    if source_fps is not None and not (math.isfinite(source_fps) and source_fps > 0):
        raise InputError(f"--source-fps must be a positive number, got {source_fps}")
    if dataset == "bvh":
        return prepare_bvh(
            raw,
            out=out,
            splits=splits,
            seed=seed,
            fps=BVH_DEFAULT_FPS if fps is None else fps,
            major_joints=major_joints,
            unit_joint=unit_joint,
            progress=progress,
        )
    started = time.perf_counter()
    raw = Path(raw)
    files = find_motion_files(raw)
    lists = SplitLists.from_dir(splits) if splits is not None else None
    aliases = {"validation": "test"} if dataset in ("h36m", "cmu") else {}
    report = PrepareReport(out=Path(out), dataset=dataset, files=len(files), split_aliases=aliases)
    unmatched = None
    with StoreWriter(
        out, dataset=dataset, skeleton=_SKELETON[dataset], fps=_FPS[dataset], split_aliases=aliases
    ) as writer:
        for path in tqdm(files, desc=f"prepare {dataset}", unit="file", disable=None if progress else True):
            rel = path.relative_to(raw).as_posix()
            if dataset == "amass":
                split = _listed_split(rel, raw=raw, lists=lists, seed=seed)
                if split is None:
                    report.unmatched += 1
                    unmatched = unmatched or rel
                    continue
                motion = read_amass(path, fps=source_fps)
                if motion.num_frames < AMASS_MIN_FRAMES:
                    report.dropped_short += 1
                    continue
                fields = {"subject": path.parent.name}
            else:
                motion, split, fields = _read_fixed_split(dataset, path, rel, seed=seed)
            name = fields.pop("name", str(PurePosixPath(rel).with_suffix("")))
            writer.add(motion, name=name, split=split, source=rel, **fields)
            report.sequences[split] += 1
            report.frames[split] += motion.num_frames
        if writer.num_sequences == 0:
            why = (
                [f"{report.dropped_short} of them shorter than {AMASS_MIN_FRAMES} frames at 60 fps"]
                if report.dropped_short
                else []
            )
            if unmatched is not None:
                why.insert(0, f"{report.unmatched} match no split list entry: {lists.describe_mismatch(unmatched)}")
            raise InputError(f"{raw}: no sequence left to write from {len(files)} files ({'; '.join(why)})")
    report.seconds = time.perf_counter() - started
    return report


def _read_fixed_split(dataset: str, path: Path, rel: str, *, seed: int):
    """H3.6M or CMU file → (motion, split, record fields)."""
    if dataset == "h36m":
        motion = read_h36m(path)
        info = motion.meta
        fields = {
            "name": info["name"],
            "action": info["action"],
            "subject": info["subject"],
            "subaction": info["subaction"],
        }
        return motion, _h36m_split(info["subject"], path), fields
    motion = read_cmu(path)
    number = path.stem.rsplit("_", 1)[-1]
    fields = {"action": motion.meta["action"], "subaction": int(number) if number.isdigit() else None}
    # Outside train/test folders: a train/test hash split (validation reuses test, as for H3.6M).
    return motion, motion.meta["split"] or hash_split(rel, seed=seed, fractions=(0.9, 0.0, 0.1)), fields


def _listed_split(rel: str, *, raw: Path, lists: SplitLists | None, seed: int) -> str | None:
    """AMASS and BVH: the user's lists, else ``train/``/``validation/``/``test/`` top folders, else the hash split."""
    if lists is not None:
        return lists.lookup(rel, raw_name=raw.resolve().name)
    top = PurePosixPath(rel).parts[0]
    if top == "test":
        return "test"
    if top in ("validation", "val"):
        return "validation"
    if top == "train":
        return carve_validation(rel, seed=seed)
    return hash_split(rel, seed=seed)


# ------------------------------------------------------------------------------------------ BVH


def prepare_bvh(
    raw: str | Path,
    *,
    out: str | Path,
    fps: float = BVH_DEFAULT_FPS,
    splits: str | Path | None = None,
    seed: int = 0,
    major_joints: Sequence[str] | None = None,
    unit_joint: str | None = None,
    progress: bool = True,
) -> PrepareReport:
    """Every ``*.bvh`` below ``raw`` → a store at ``fps`` that records the files' shared skeleton.

    The first file (sorted by path) sets the hierarchy; any file whose joints, parents or offsets
    differ raises :class:`InputError` naming it and the first differing joint. Offsets and root
    positions are divided by the thigh (:func:`~posecast.data.formats.bvh.thigh_unit`).
    """
    if not (math.isfinite(fps) and fps > 0):
        raise InputError(f"--fps must be a positive number, got {fps}")
    started = time.perf_counter()
    raw = Path(raw)
    files = find_motion_files(raw, suffixes=_BVH_SUFFIX_RANK)
    lists = SplitLists.from_dir(splits) if splits is not None else None
    first = _read_plain_bvh(files[0])
    skeleton, unit = dataset_skeleton(first, major_joints=major_joints, knee=unit_joint)
    report = PrepareReport(out=Path(out), dataset="bvh", files=len(files))
    info = {**unit, "unit_source": files[0].relative_to(raw).as_posix(), "source_fps": [], "resampling": []}
    unmatched = None
    split_of = {
        path: _listed_split(path.relative_to(raw).as_posix(), raw=raw, lists=lists, seed=seed) for path in files
    }
    if lists is not None and not any(split_of.values()):
        raise InputError(
            f"{raw}: no sequence left to write: none of the {len(files)} files matches the split lists; "
            f"{lists.describe_mismatch(files[0].relative_to(raw).as_posix())}"
        )
    report.notes += _ensure_validation(split_of, raw=raw, lists=lists, seed=seed)
    with StoreWriter(out, dataset="bvh", skeleton=skeleton, fps=fps) as writer:
        for path in tqdm(files, desc="prepare bvh", unit="file", disable=None if progress else True):
            rel = path.relative_to(raw).as_posix()
            split = split_of[path]
            if split is None:
                report.unmatched += 1
                unmatched = unmatched or rel
                continue
            motion = first if path == files[0] else _read_plain_bvh(path)
            _check_hierarchy(motion, first, path=path, reference=files[0])
            motion = _bvh_to_store_units(motion, unit=unit["unit_length"], fps=fps)
            _note_rate(info, motion)
            subject = path.parent.name if path.parent != raw else None
            writer.add(motion, name=str(PurePosixPath(rel).with_suffix("")), split=split, subject=subject, source=rel)
            report.sequences[split] += 1
            report.frames[split] += motion.num_frames
        if writer.num_sequences == 0:
            raise InputError(
                f"{raw}: no sequence left to write: none of the {len(files)} files matches the split lists; "
                f"{lists.describe_mismatch(unmatched)}"
            )
        writer.info.update(info)
    report.notes += _bvh_notes(skeleton, info, fps=fps)
    report.seconds = time.perf_counter() - started
    return report


def _ensure_validation(
    split_of: dict[Path, str | None], *, raw: Path, lists: SplitLists | None, seed: int
) -> list[str]:
    """At least one validation file, which training needs: else the train file of highest hash moves there.

    A few files in ``train/`` and ``test/`` folders can leave the hash carve-out empty. Lists or a
    single train file that give no validation file are an error here rather than in ``train``.
    """
    if "validation" in split_of.values():
        return []
    train = sorted(
        (p for p, split in split_of.items() if split == "train"),
        key=lambda p: hash_fraction(p.relative_to(raw).as_posix(), seed=seed),
        reverse=True,
    )
    if lists is not None:
        raise InputError(
            f"{lists.source}: the split lists give no validation file (training needs one); "
            "list some in validation_fnames.txt"
        )
    if len(train) < 2:
        raise InputError(
            f"{raw}: no validation file and too few train files to take one from; add a validation/ "
            "folder beside train/ and test/ (or --splits lists)"
        )
    split_of[train[0]] = "validation"
    return [f"validation: {train[0].relative_to(raw).as_posix()} (no validation/ folder, and the hash split gave none)"]


def _read_plain_bvh(path: Path) -> BvhMotion:
    # The file's own hierarchy, even where it matches a preset: one store, one skeleton.
    return read_bvh(path, match_preset=False)


def _check_hierarchy(motion: BvhMotion, first: BvhMotion, *, path: Path, reference: Path) -> None:
    difference = hierarchy_difference(motion, first)
    if difference is not None:
        raise InputError(
            f"{path}: {difference} (reference {reference}); all BVH files of a dataset must share one "
            "hierarchy — prepare the other skeleton into its own store"
        )


def _bvh_to_store_units(motion: BvhMotion, *, unit: float, fps: float):
    """Root positions in thigh units (those of the recorded offsets), frames at ``fps``."""
    source_fps = motion.fps
    trans = None if motion.trans is None else motion.trans / unit
    scaled = motion.with_frames(motion.expmap, trans, motion.fps)
    out = resample_motion(scaled, fps)
    out.meta["source_fps"] = source_fps
    return out


def _note_rate(info: dict, motion) -> None:
    rate, how = round(float(motion.meta["source_fps"]), 4), motion.meta["resampling"]
    if rate not in info["source_fps"]:
        info["source_fps"].append(rate)
    if how not in info["resampling"]:
        info["resampling"].append(how)


def _bvh_notes(skeleton, info: dict, *, fps: float) -> list[str]:
    rates = ", ".join(f"{r:g}" for r in info["source_fps"])
    return [
        f"skeleton: {skeleton.num_joints} joints, {skeleton.num_major} major; unit = OFFSET of {info['unit_joint']!r} "
        f"({info['unit_length']:g} file units, the thigh)",
        f"frame rate: {rates} fps -> {fps:g} ({'; '.join(info['resampling'])})",
    ]
