"""The one place dataset names live: the :class:`Dataset` type, its registry and the lookups.

An entry says everything the rest of posecast needs about a dataset: its reader, its frame rates,
its skeleton, how its files are laid out (so ``view``/``render`` detect a file's format), how
``prepare`` splits it, which ``prepare`` options it takes and where a raw folder keeps one sequence.
This module imports no format: each format module registers its entry with ``register_dataset(Dataset(...))``
beside its reader, and :mod:`posecast.data.catalog` (above the formats) imports the built-in ones, which
the registry does on its first read. Adding a dataset is one entry beside its reader and one import in
the catalog (``tests/data/test_datasets.py`` shows it).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path

from posecast.data.motion import Motion
from posecast.errors import InputError
from posecast.registry import Registry

__all__ = [
    "Dataset",
    "Layout",
    "DATASETS",
    "PREPARE_OPTIONS",
    "SET_OPTIONS",
    "TEXT_SUFFIXES",
    "register_dataset",
    "unregister_dataset",
    "get_dataset",
    "list_datasets",
    "dataset_fps",
    "matching_datasets",
    "layouts_line",
    "read_motion",
]

TEXT_SUFFIXES = (".txt", ".csv")

#: the options of ``posecast prepare`` a dataset may take beyond ``--raw/--out/--seed`` (``Dataset.options``).
PREPARE_OPTIONS = (
    "splits",
    "source_fps",
    "fps",
    "major_joints",
    "unit_joint",
    "train_sets",
    "validation_sets",
    "test_sets",
    "include",
)
#: the ``prepare`` options that name the sub-datasets (top folders) of each split (``Dataset.subsets``)
SET_OPTIONS = {"train_sets": "train", "validation_sets": "validation", "test_sets": "test"}


@dataclass(frozen=True)
class Layout:
    """One way a dataset's raw frames sit in a file.

    ``columns``: values a frame (None: the file itself says, as a BVH hierarchy does); ``key``: the
    ``.npz`` array holding the (T, columns) table (None: no ``.npz`` form); ``suffixes``: the file
    types of this layout.
    """

    columns: int | None
    key: str | None = None
    suffixes: tuple[str, ...] = (*TEXT_SUFFIXES, ".npz")


@dataclass(frozen=True, eq=False)  # one entry a name: identity is equality (and hashing ignores the aliases dict)
class Dataset:
    """A registered dataset.

    - ``reader(path, **options) -> Motion`` (or a list: one file, several people) at the protocol rate;
      ``options``: the ``prepare`` options the user gave that the dataset takes, but ``splits``.
      None: a generated dataset, no raw files.
    - ``skeleton``: a preset name, or None for files that carry their own hierarchy (BVH).
    - ``fps``: the protocol rate of the store (None: ``prepare --fps``); ``source_fps``: the rate of
      the files (None: each file stores its own).
    - ``layouts``: how its files look, for ``view``/``render``/``export`` to detect the format;
      ``suffixes``: file types ``prepare`` reads besides those of its layouts (files nothing detects:
      ``amass-3d`` reads ``amass``'s files another way, 3DPW's pickles hold several people).
    - ``split(motion, rel, seed) -> split``: a fixed split read from the file (None: the user's
      ``--splits`` lists, else ``train/ validation/ test/`` folders, else the hash split).
    - ``split_aliases``: splits that reuse another (H3.6M, CMU: ``{"validation": "test"}``).
    - ``record(motion) -> dict``: fields of the store record (``name``, ``action``, ``subject``,
      ``subaction``); ``min_frames``: shorter sequences are dropped; ``min_source_frames``: the same on the
      file's own frame count before any resampling (``Motion.meta["source_frames"]``).
    - ``subsets``: ``{split: sub-dataset names}``, the split of each file by its top folder under the raw
      folder (AMASS's sub-datasets); the ``--train-sets/--validation-sets/--test-sets`` options replace them,
      and split an entry without ``subsets`` that takes them (``amass``) the same way.
    - ``options``: the ``posecast prepare`` options it takes (names from ``PREPARE_OPTIONS``).
    - ``actions``: the benchmark's actions (H3.6M 15, CMU 8), all a per-action table's average should
      cover; sequences of any other action (``Motion.meta["action"]``) are left out of the store unless
      ``prepare --include`` names it (CMU: ``walking_extra``). Empty: no per-action benchmark, all kept.
    - ``prepare(raw, *, out, splits, seed, progress, **options) -> PrepareReport``: a pipeline of its
      own, for files whose skeleton the store must record (BVH); None: the generic one.
    - ``raw_files(raw, *, split, subject, action, subaction) -> (path, ...)``: where a raw folder of the
      original release keeps one sequence, the preferred file first (the protocols that score a raw folder,
      H3.6M's and CMU's, read it through this); None: its protocols read prepared stores only.
    """

    name: str
    reader: Callable[..., Motion] | None
    skeleton: str | None
    fps: float | None
    source_fps: float | None = None
    layouts: tuple[Layout, ...] = ()
    suffixes: tuple[str, ...] = ()
    split_aliases: Mapping[str, str] = field(default_factory=dict)
    split: Callable[[Motion, str, int], str] | None = None
    record: Callable[[Motion], dict] | None = None
    min_frames: int = 0
    min_source_frames: int = 0
    subsets: Mapping[str, tuple[str, ...]] | None = None
    options: tuple[str, ...] = ()
    actions: tuple[str, ...] = ()
    prepare: Callable | None = None
    raw_files: Callable[..., tuple[Path, ...]] | None = None
    description: str = ""

    def __post_init__(self):
        unknown = sorted(set(self.options) - set(PREPARE_OPTIONS))
        if unknown:
            raise ValueError(f"dataset {self.name!r}: unknown prepare options {unknown}; known {list(PREPARE_OPTIONS)}")

    def describe_layouts(self) -> str:
        """``66, 72, 156 or 165 values a frame (npz key 'poses')``; ``the file's own skeleton (.bvh)``."""
        counts = [str(layout.columns) for layout in self.layouts if layout.columns is not None]
        values = (", ".join(counts[:-1]) + " or " if len(counts) > 1 else "") + counts[-1] if counts else ""
        keys = sorted({layout.key for layout in self.layouts if layout.key})
        suffixes = sorted({s for layout in self.layouts for s in layout.suffixes} - {".npz", *TEXT_SUFFIXES})
        where = [f"npz key {k!r}" for k in keys] + list(suffixes)
        head = f"{values} values a frame" if values else "the file's own skeleton"
        return head + (f" ({', '.join(where)})" if where else "")

    def rate(self) -> str:
        """``"50 -> 25"`` (file rate -> protocol rate), ``"60"``, ``"file's -> 60"``, ``"file's -> --fps"``."""
        source = "file's" if self.source_fps is None else f"{self.source_fps:g}"
        if self.fps is None:
            return f"{source} -> --fps"
        return f"{self.fps:g}" if self.source_fps == self.fps else f"{source} -> {self.fps:g}"


#: the registered datasets; the first read imports the built-in ones (:mod:`posecast.data.catalog`)
DATASETS: Registry[Dataset] = Registry("dataset", builtins=("posecast.data.catalog",))


def register_dataset(dataset: Dataset) -> Dataset:
    """Add ``dataset`` under ``dataset.name``; a second entry of the same name is an error."""
    return DATASETS.add(dataset.name, dataset)


def unregister_dataset(name: str) -> None:
    """Remove a registered dataset (a test's toy format, after the test)."""
    DATASETS.pop(name, None)


def list_datasets() -> list[str]:
    """The registered dataset names, sorted."""
    return DATASETS.names()


def get_dataset(name: str) -> Dataset:
    """The entry of ``name``; an unknown name is an :class:`InputError` listing the known ones."""
    return DATASETS[name]


def dataset_fps(skeleton: str) -> float | None:
    """The protocol rate of the first registered dataset on preset ``skeleton`` (None if none is)."""
    return next((d.fps for d in DATASETS.values() if d.skeleton == skeleton and d.fps is not None), None)


def matching_datasets(suffix: str, *, columns: int | None = None, key: str | None = None) -> list[Dataset]:
    """The datasets with a layout for files of ``suffix`` whose table has ``columns`` values a frame
    (``key``: the ``.npz`` array it sits in; ``columns`` None: match on the suffix and key alone), in
    registration order: the shipped formats first, so a layout a later entry repeats keeps its meaning."""
    return [
        d
        for d in DATASETS.values()
        if d.reader is not None
        and any(
            suffix in layout.suffixes
            and (key is None or layout.key == key)
            and (columns is None or layout.columns in (None, columns))
            for layout in d.layouts
        )
    ]


def layouts_line() -> str:
    """``amass 66, 72, 156 or 165 values a frame (npz key 'poses'); bvh the file's own skeleton (.bvh); ...``."""
    return "; ".join(
        f"{name} {get_dataset(name).describe_layouts()}" for name in list_datasets() if get_dataset(name).layouts
    )


def read_motion(path, *, dataset: str) -> Motion:
    """Read ``path`` with the reader of the registered ``dataset``, at its protocol rate."""
    entry = get_dataset(dataset)
    if entry.reader is None:
        raise InputError(f"{path}: {entry.name} is generated, it has no files to read")
    return entry.reader(path)
