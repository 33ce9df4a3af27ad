"""``posecast prepare``: convert a raw dataset folder into a :class:`~posecast.data.store.MotionStore`.

Per dataset (SPEC §1):

- ``h36m``: ``S{subject}/{action}_{sub}.{txt,npz}`` at 25 fps; train subjects 1, 6, 7, 8, 9, 11,
  test subject 5, which is also the validation set (``split_aliases = {"validation": "test"}``).
- ``amass``: any ``*.npz`` (official ``*_poses.npz`` or body66 copies) or 66-column ``*.txt``
  below the raw folder, at 60 fps; sequences shorter than 180 frames at 60 fps are dropped.
  Split: the user's lists (``splits`` folder, see :mod:`posecast.data.splits`); otherwise top
  folders ``train/`` and ``test/`` where present (test → test, a deterministic validation part
  carved out of train); otherwise a deterministic hash split (90 / 5 / 5).
- ``cmu``: ``{train,test}/{action}/{action}_{n}.{txt,npz}``, every 2nd frame (60 fps); the
  folders give the split and, as for H3.6M, validation reuses test. Files outside those two
  folders get the hash split.

Where a ``.txt`` and its ``.npz`` copy both exist, the original ``.txt`` is read.
"""

from __future__ import annotations

import time
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path, PurePosixPath

from tqdm import tqdm

from posecast.data.formats import read_amass, read_cmu, read_h36m
from posecast.data.formats.h36m import H36M_TEST_SUBJECTS, H36M_TRAIN_SUBJECTS
from posecast.data.splits import SplitLists, carve_validation, hash_split
from posecast.data.store import StoreWriter
from posecast.errors import InputError

__all__ = ["DATASET_NAMES", "AMASS_MIN_FRAMES", "PrepareReport", "find_motion_files", "prepare"]

DATASET_NAMES = ("h36m", "amass", "cmu")
AMASS_MIN_FRAMES = 180  # protocol: SPEC §1 — SPL drops AMASS sequences shorter than 180 frames at 60 fps
_FPS = {"h36m": 25.0, "amass": 60.0, "cmu": 60.0}
_SKELETON = {"h36m": "h36m", "amass": "smpl", "cmu": "cmu"}
_SUFFIX_RANK = {".txt": 0, ".csv": 1, ".npz": 2}  # the original text format first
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
    seconds: float = 0.0

    def lines(self) -> list[str]:
        splits = ", ".join(
            f"{s} = {self.split_aliases[s]}" if s in self.split_aliases else f"{s} {self.sequences[s]} ({self.frames[s]} frames)"
            for s in ("train", "validation", "test")
        )
        out = [f"{self.dataset}: {self.files} files -> {sum(self.sequences.values())} sequences: {splits}"]
        if self.dropped_short:
            out.append(f"dropped {self.dropped_short} sequences shorter than {AMASS_MIN_FRAMES} frames at 60 fps")
        if self.unmatched:
            out.append(f"left out {self.unmatched} files that match no entry of the split lists")
        out.append(f"wrote {self.out} in {self.seconds:.1f} s")
        return out


def find_motion_files(raw: str | Path) -> list[Path]:
    """Motion files below ``raw`` (``.txt``, ``.csv``, ``.npz``), sorted.

    Skipped: hidden paths, AMASS ``shape.npz`` files, ``README*`` / ``LICENSE*`` documents.

    Where the same relative path exists with several suffixes, only the original text is kept.
    Raises :class:`InputError` for a missing folder or one without motion files.
    """
    raw = Path(raw)
    if not raw.is_dir():
        raise InputError(f"{raw}: raw data folder not found")
    chosen: dict[PurePosixPath, Path] = {}
    for path in raw.rglob("*"):
        rel = PurePosixPath(path.relative_to(raw).as_posix())
        if path.suffix.lower() not in _SUFFIX_RANK or path.name in _SKIP_NAMES or path.name.lower().startswith(_SKIP_PREFIXES):
            continue
        if any(p.startswith(".") for p in rel.parts):
            continue
        if not path.is_file():
            continue
        key = rel.with_suffix("")
        if key not in chosen or _SUFFIX_RANK[path.suffix.lower()] < _SUFFIX_RANK[chosen[key].suffix.lower()]:
            chosen[key] = path
    if not chosen:
        raise InputError(f"{raw}: no motion files (*.txt, *.npz) found")
    return [chosen[k] for k in sorted(chosen)]


def _h36m_split(subject: int, path: Path) -> str:
    if subject in H36M_TRAIN_SUBJECTS:
        return "train"
    if subject in H36M_TEST_SUBJECTS:
        return "test"
    raise InputError(f"{path}: subject S{subject} is neither a train nor the test subject of SPEC §1")


def prepare(dataset: str, *, raw: str | Path, out: str | Path, splits: str | Path | None = None, seed: int = 0,
            source_fps: float | None = None, progress: bool = True) -> PrepareReport:  # fmt: skip
    """Convert every motion file below ``raw`` and write the store ``out`` atomically.

    ``splits``: a folder of split lists (AMASS only). ``seed`` salts the hash split.
    ``source_fps``: AMASS source rate for files that store none (default 120).
    Any bad file aborts the run with an :class:`InputError` naming it; ``out`` is then untouched.
    """
    if dataset not in DATASET_NAMES:
        raise InputError(f"unknown dataset {dataset!r}; expected one of {', '.join(DATASET_NAMES)}")
    if splits is not None and dataset != "amass":
        raise InputError(f"--splits is for amass only; {dataset} has fixed splits (SPEC §1)")
    started = time.perf_counter()
    raw = Path(raw)
    files = find_motion_files(raw)
    lists = SplitLists.from_dir(splits) if splits is not None else None
    aliases = {"validation": "test"} if dataset in ("h36m", "cmu") else {}
    report = PrepareReport(out=Path(out), dataset=dataset, files=len(files), split_aliases=aliases)
    with StoreWriter(out, dataset=dataset, skeleton=_SKELETON[dataset], fps=_FPS[dataset], split_aliases=aliases) as writer:
        for path in tqdm(files, desc=f"prepare {dataset}", unit="file", disable=not progress):
            rel = path.relative_to(raw).as_posix()
            if dataset == "amass":
                split = _amass_split(rel, raw=raw, lists=lists, seed=seed)
                if split is None:
                    report.unmatched += 1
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
            raise InputError(f"{raw}: no sequence left to write (unmatched {report.unmatched}, too short {report.dropped_short})")
    report.seconds = time.perf_counter() - started
    return report


def _read_fixed_split(dataset: str, path: Path, rel: str, *, seed: int):
    """H3.6M or CMU file → (motion, split, record fields)."""
    if dataset == "h36m":
        motion = read_h36m(path)
        info = motion.meta
        fields = {"name": info["name"], "action": info["action"], "subject": info["subject"], "subaction": info["subaction"]}
        return motion, _h36m_split(info["subject"], path), fields
    motion = read_cmu(path)
    number = path.stem.rsplit("_", 1)[-1]
    fields = {"action": motion.meta["action"], "subaction": int(number) if number.isdigit() else None}
    # Outside train/test folders: a train/test hash split (validation reuses test, as for H3.6M).
    return motion, motion.meta["split"] or hash_split(rel, seed=seed, fractions=(0.9, 0.0, 0.1)), fields


def _amass_split(rel: str, *, raw: Path, lists: SplitLists | None, seed: int) -> str | None:
    if lists is not None:
        return lists.lookup(rel, raw_name=raw.resolve().name)
    top = PurePosixPath(rel).parts[0]
    if top == "test":
        return "test"
    if top == "train":
        return carve_validation(rel, seed=seed)
    return hash_split(rel, seed=seed)
