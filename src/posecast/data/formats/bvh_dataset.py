"""The ``bvh`` dataset: a folder of BVH files that share one hierarchy, prepared into one store.

Any ``*.bvh`` below the raw folder (e.g. CMU's BVH conversion); the first file (sorted by path)
sets the hierarchy and a file that differs is refused, naming the first differing joint. The store
records that skeleton (``skeleton_spec``: offsets in thigh units, see
:func:`~posecast.data.formats.bvh.dataset_skeleton`) and root positions in the same units. Frames are
resampled to ``fps`` (default 60: CMU's 120 Hz keeps every 2nd frame). Split as for AMASS: the user's
lists, else ``train/``/``validation/``/``test/`` top folders, else the hash split; where that leaves no
validation file, the train file of highest hash validates.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from pathlib import Path, PurePosixPath

from tqdm import tqdm

from posecast.data.datasets import Dataset, Layout, register_dataset
from posecast.data.formats.bvh import BvhMotion, dataset_skeleton, hierarchy_difference, read_bvh
from posecast.data.prepare import PrepareReport, find_motion_files, listed_split
from posecast.data.resampling import resample_motion
from posecast.data.splits import SplitLists, hash_fraction
from posecast.data.store import StoreWriter
from posecast.errors import InputError

__all__ = ["BVH", "BVH_DEFAULT_FPS", "prepare_bvh"]

BVH_DEFAULT_FPS = 60.0
_BVH_SUFFIX_RANK = {".bvh": 0}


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
    report = PrepareReport(out=Path(out), dataset="bvh", files=len(files), fps=fps)
    info = {**unit, "unit_source": files[0].relative_to(raw).as_posix()}
    unmatched = None
    split_of = {path: listed_split(path.relative_to(raw).as_posix(), raw=raw, lists=lists, seed=seed) for path in files}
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
            subject = path.parent.name if path.parent != raw else None
            writer.add(motion, name=str(PurePosixPath(rel).with_suffix("")), split=split, subject=subject, source=rel)
            report.added(motion, split)
        if writer.num_sequences == 0:
            raise InputError(
                f"{raw}: no sequence left to write: none of the {len(files)} files matches the split lists; "
                f"{lists.describe_mismatch(unmatched)}"
            )
        writer.info.update(info)
    report.notes += _bvh_notes(skeleton, info)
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
    trans = None if motion.trans is None else motion.trans / unit
    return resample_motion(motion.with_frames(motion.expmap, trans, motion.fps), fps)  # meta keeps source_fps


def _bvh_notes(skeleton, info: dict) -> list[str]:
    return [
        f"skeleton: {skeleton.num_joints} joints, {skeleton.num_major} major; unit = OFFSET of {info['unit_joint']!r} "
        f"({info['unit_length']:g} file units, the thigh)"
    ]


BVH = register_dataset(
    Dataset(
        name="bvh",
        reader=read_bvh,  # a preset's joints come back as that preset (view, render); prepare keeps the file's own
        skeleton=None,  # the files' own hierarchy, recorded in the store
        fps=None,  # --fps, default BVH_DEFAULT_FPS
        source_fps=None,  # each file's Frame Time
        layouts=(Layout(None, suffixes=(".bvh",)),),
        options=("splits", "fps", "major_joints", "unit_joint"),
        prepare=prepare_bvh,
        description="BVH files sharing one hierarchy (any skeleton)",
    )
)
