"""``posecast prepare``: convert a raw dataset folder into a :class:`~posecast.data.store.MotionStore`.

What each dataset's files are, how they split and at what rate they are stored is its entry in
:mod:`posecast.data.datasets` (``posecast list datasets``); this module runs one entry's reader over
every motion file of a folder (docs/datasets.md):

- a fixed split read from the file (``Dataset.split``: H3.6M's subjects, CMU's ``train/`` and
  ``test/`` folders, whose validation reuses test through ``split_aliases``); otherwise
- the split of each top folder (AMASS's sub-datasets, :func:`subset_splits`): the user's
  ``--train-sets/--validation-sets/--test-sets`` (amass-3d, amass), else ``Dataset.subsets`` (amass-3d:
  the papers' lists); without validation sets, validation reuses test; otherwise
- the user's split lists (``--splits`` folder, see :mod:`posecast.data.splits`), else top folders
  ``train/``, ``validation/`` (or ``val/``) and ``test/`` where present (without a validation
  folder, a deterministic validation part is carved out of train), else a deterministic hash
  split (90 / 5 / 5);
- sequences shorter than ``Dataset.min_frames`` are dropped (AMASS: 180 frames at 60 fps);
- sequences of actions outside the benchmark's (``Dataset.actions``: CMU's ``walking_extra``) are left
  out unless ``include`` names them.

Each record keeps what the reader says of its source file (``Motion.meta``: ``source_fps``, ``stride``,
``source_frames``; :data:`~posecast.data.store.SOURCE_FIELDS`); the report counts the source rates.

A dataset whose files carry their own skeleton (BVH) runs a pipeline of its own (``Dataset.prepare``,
:mod:`posecast.data.formats.bvh_dataset`). Where a ``.txt`` and its ``.npz`` copy both exist, the
original ``.txt`` is read.
"""

from __future__ import annotations

import math
import time
from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path, PurePosixPath

from tqdm import tqdm

from posecast.data.datasets import PREPARE_OPTIONS, SET_OPTIONS, Dataset, get_dataset, list_datasets
from posecast.data.motion import capture_fps_problem
from posecast.data.splits import SplitLists, carve_validation, hash_split
from posecast.data.store import StoreWriter, source_fields
from posecast.errors import InputError

__all__ = ["PrepareReport", "find_motion_files", "listed_split", "prepare", "subset_splits"]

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
    left_out: Counter = field(default_factory=Counter)  # action outside the benchmark → sequences
    unmatched: int = 0  # files not in the user's split lists
    split_aliases: dict = field(default_factory=dict)
    notes: list = field(default_factory=list)  # dataset-specific lines (BVH: skeleton, unit)
    source_rates: Counter = field(default_factory=Counter)  # (source_fps, stride) → sequences
    fps: float | None = None  # the store's rate
    seconds: float = 0.0

    def added(self, motion, split: str) -> None:
        """Count one sequence written to ``split``: its frames and its source rate and stride (``source_fields``)."""
        self.sequences[split] += 1
        self.frames[split] += motion.num_frames
        source = source_fields(motion.meta)
        if source["source_fps"] is not None:
            self.source_rates[round(source["source_fps"], 3), source["stride"]] += 1  # a BVH Frame Time: 120.00005

    def rates_line(self) -> str | None:
        """``source rates: 120 Hz ×234 (stride 4), 60 Hz ×2 (stride 2) -> 30 fps`` (None: no reader said)."""
        if not self.source_rates:
            return None

        def how(stride):
            return " (resampled)" if stride is None else "" if stride == 1 else f" (stride {stride})"

        rates = sorted(self.source_rates.items(), key=lambda item: (-item[1], -item[0][0]))
        text = ", ".join(f"{fps:g} Hz ×{count}{how(stride)}" for (fps, stride), count in rates)
        return f"source rates: {text}" + (f" -> {self.fps:g} fps" if self.fps is not None else "")

    def lines(self) -> list[str]:
        splits = ", ".join(
            f"{s} = {self.split_aliases[s]}"
            if s in self.split_aliases
            else f"{s} {self.sequences[s]} ({self.frames[s]} frames)"
            for s in ("train", "validation", "test")
        )
        out = [f"{self.dataset}: {self.files} files -> {sum(self.sequences.values())} sequences: {splits}"]
        if self.dropped_short:
            out.append(f"dropped {self.dropped_short} sequences {_too_short(get_dataset(self.dataset))}")
        if self.unmatched:
            out.append(f"left out {self.unmatched} files that match no entry of the split lists (or sub-datasets)")
        if self.left_out:
            actions = ", ".join(f"{action} ({count})" for action, count in sorted(self.left_out.items()))
            first = min(self.left_out)
            out.append(
                f"left out the sequences of actions outside the benchmark: {actions}; --include {first} keeps them"
            )
        rates = self.rates_line()
        out += ([rates] if rates else []) + self.notes
        out.append(f"wrote {self.out} in {self.seconds:.1f} s")
        return out


def _too_short(entry: Dataset) -> str:
    if entry.min_source_frames:
        return f"shorter than {entry.min_source_frames} frames before the stride"
    return f"shorter than {entry.min_frames} frames at {entry.fps:g} fps"


def _names(value) -> tuple[str, ...]:
    """``"A,B"`` or ``["A", "B"]`` → ``("A", "B")``."""
    items = value.split(",") if isinstance(value, str) else value
    return tuple(str(item).strip() for item in items if str(item).strip())


def subset_splits(entry: Dataset, given: dict) -> dict[str, str] | None:
    """``{sub-dataset: split}``, the split of each file by its top folder: the user's
    ``--train-sets/--validation-sets/--test-sets`` where any is given (the others then empty), else the
    entry's ``Dataset.subsets`` (amass-3d: the papers' lists); None where neither is (amass: its hash split,
    docs/datasets.md#amass)."""
    user = {SET_OPTIONS[k]: _names(v) for k, v in given.items() if k in SET_OPTIONS and v is not None}
    if user and given.get("splits") is not None:
        flags = ", ".join("--" + k.replace("_", "-") for k in SET_OPTIONS if given.get(k) is not None)
        raise InputError(f"--splits and {flags} both assign the splits; give the split lists or the sub-datasets")
    lists = user if user else entry.subsets
    if lists is None:
        return None
    table: dict[str, str] = {}
    for split, names in lists.items():
        for name in names:
            if table.setdefault(name, split) != split:
                raise InputError(f"sub-dataset {name!r} is listed for both {table[name]} and {split}")
    return table


def _motions(read) -> list:
    return read if isinstance(read, list) else [read]


def find_motion_files(raw: str | Path, *, suffixes: dict[str, int] | None = None) -> list[Path]:
    """Motion files below ``raw`` (``.txt``, ``.csv``, ``.npz``; or the keys of ``suffixes``), sorted.

    Skipped: hidden paths, AMASS ``shape.npz`` files, ``README*`` / ``LICENSE*`` documents.

    Where the same relative path exists with several suffixes, only the one of lowest rank (the
    original text) is kept. Raises :class:`InputError` for a missing folder or one without motion files.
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


def _suffix_rank(entry: Dataset) -> dict[str, int]:
    """The entry's file types, text before ``.npz`` copies, then in the order its layouts name them."""
    suffixes = dict.fromkeys([*(s for layout in entry.layouts for s in layout.suffixes), *entry.suffixes])
    ordered = sorted(suffixes, key=lambda s: _SUFFIX_RANK.get(s, len(_SUFFIX_RANK)))
    return {suffix: i for i, suffix in enumerate(ordered)}


def _check_options(entry: Dataset, given: dict) -> None:
    for option, value in given.items():
        if value is None or option in entry.options:
            continue
        takers = [name for name in list_datasets() if option in get_dataset(name).options]
        why = (
            "has the benchmark's fixed splits" if entry.split is not None and option == "splits" else "does not take it"
        )
        flag = "--" + option.replace("_", "-")
        raise InputError(f"{flag} is for {' and '.join(takers) or 'no dataset'} only; {entry.name} {why}")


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
    train_sets: str | Sequence[str] | None = None,
    validation_sets: str | Sequence[str] | None = None,
    test_sets: str | Sequence[str] | None = None,
    include: Sequence[str] | None = None,
    progress: bool = True,
) -> PrepareReport:
    """Convert every motion file below ``raw`` with the registered ``dataset`` and write the store ``out`` atomically.

    ``splits``: a folder of split lists. ``seed`` salts the hash split. ``source_fps``: AMASS source
    rate for files that store none (default 120). BVH only: ``fps`` the store's rate (default 60),
    ``major_joints`` joint names (default all but the root), ``unit_joint`` the knee joint whose
    OFFSET is the thigh unit (default: found by name). ``train_sets`` … ``test_sets`` (amass-3d, amass): the
    sub-datasets (top folders, ``"A,B"`` or a list) of each split, replacing amass-3d's papers' lists
    (docs/datasets.md#amass-3d) or amass's hash split (docs/datasets.md#amass; not together with ``splits``).
    CMU only: ``include`` actions outside the benchmark to keep (``walking_extra``; Li et al. and LTD train
    without it). An option the dataset does not take (``Dataset.options``), or any bad file, aborts the run
    with an :class:`InputError`; ``out`` is then untouched.
    """
    entry = get_dataset(dataset)
    given = dict(zip(PREPARE_OPTIONS, (splits, source_fps, fps, major_joints, unit_joint)))
    given.update(train_sets=train_sets, validation_sets=validation_sets, test_sets=test_sets, include=include)
    _check_options(entry, given)
    if source_fps is not None and not (math.isfinite(source_fps) and source_fps > 0):
        raise InputError(f"--source-fps must be a positive number, got {source_fps}")
    if source_fps is not None and capture_fps_problem(source_fps) is not None:
        raise InputError(f"--source-fps {source_fps:g}: {capture_fps_problem(source_fps)}")
    if entry.reader is None:
        raise InputError(f"{entry.name} has no raw files to prepare: it is generated ({entry.description})")
    by_set = subset_splits(entry, given)
    not_read = ("splits", "include", *SET_OPTIONS)  # prepare's own options, not the reader's
    options = {k: v for k, v in given.items() if v is not None and k not in not_read}
    if entry.prepare is not None:
        return entry.prepare(raw, out=out, splits=splits, seed=seed, progress=progress, **options)
    started = time.perf_counter()
    raw = Path(raw)
    files = find_motion_files(raw, suffixes=_suffix_rank(entry))
    lists = SplitLists.from_dir(splits) if splits is not None else None
    aliases = dict(entry.split_aliases)
    if by_set is not None and "validation" not in by_set.values():
        aliases["validation"] = "test"  # the user's lists name no validation sets: validate on the test sets
    report = PrepareReport(out=Path(out), dataset=entry.name, files=len(files), split_aliases=aliases, fps=entry.fps)
    unmatched = None
    with StoreWriter(out, dataset=entry.name, skeleton=entry.skeleton, fps=entry.fps, split_aliases=aliases) as writer:
        for path in tqdm(files, desc=f"prepare {entry.name}", unit="file", disable=None if progress else True):
            rel = path.relative_to(raw).as_posix()
            if by_set is not None:
                split = by_set.get(PurePosixPath(rel).parts[0])
            else:
                split = None if entry.split is not None else listed_split(rel, raw=raw, lists=lists, seed=seed)
            if split is None and (entry.split is None or by_set is not None):
                report.unmatched += 1
                unmatched = unmatched or rel
                continue
            motions = _motions(entry.reader(path, **options))
            for k, motion in enumerate(motions):
                action = motion.meta.get("action")
                if entry.actions and action is not None and action not in (*entry.actions, *(include or ())):
                    report.left_out[action] += 1
                    continue
                short = motion.meta.get("source_frames", motion.num_frames) < entry.min_source_frames
                if short or motion.num_frames < entry.min_frames:
                    report.dropped_short += 1
                    continue
                split_k = split or entry.split(motion, rel, seed)
                fields = entry.record(motion) if entry.record is not None else {}
                name = fields.pop("name", str(PurePosixPath(rel).with_suffix("")))
                if len(motions) > 1:
                    name = f"{name}/{k}"  # one file, several people (3DPW)
                writer.add(motion, name=name, split=split_k, source=rel, **fields)
                report.added(motion, split_k)
        if writer.num_sequences == 0:
            why = [f"{report.dropped_short} of them {_too_short(entry)}"] if report.dropped_short else []
            if unmatched is not None:
                mismatch = (
                    f"no sub-dataset of {sorted(by_set)} holds {unmatched}"
                    if by_set is not None
                    else lists.describe_mismatch(unmatched)
                )
                why.insert(0, f"{report.unmatched} match no split list entry: {mismatch}")
            raise InputError(f"{raw}: no sequence left to write from {len(files)} files ({'; '.join(why)})")
    report.seconds = time.perf_counter() - started
    return report


def listed_split(rel: str, *, raw: Path, lists: SplitLists | None, seed: int) -> str | None:
    """The split of a dataset without fixed splits: the user's lists (None: not listed), else
    ``train/``/``validation/``/``test/`` top folders, else the hash split."""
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
