"""Train / validation / test assignment: deterministic hashes and user split lists.

Hash split
----------
A file's split depends only on its own relative path (extension dropped, so a ``.txt`` and its
``.npz`` copy agree) and ``seed``: ``h = sha1(f"{seed}:{path}")`` read as a fraction in [0, 1)
is compared with the cumulative fractions (default 90 / 5 / 5). Adding or removing other files
never moves a file to another split.

Split lists (SPL's ``{training,validation,test}_fnames.txt``)
------------------------------------------------------------
SPL's lists name DIP's flattened copies of AMASS, e.g.
``ACCAD/Female1General_c3dA10_SB__SB2__SB_lie_SB_to_SB_crouch_dynamics.pkl`` for AMASS
``ACCAD/Female1General_c3d/A10 - lie to crouch_poses.npz``. DIP glued the subject folder to the
file stem, wrote ``" "`` as ``_SB_`` and ``"-"`` as ``_SB2_``, and replaced ``_poses`` by
``_dynamics``. The matching rule, applied alike to list entries and to raw files:

1. key = (sub-dataset, stem): the sub-dataset is the first path component; the stem is the
   remaining components' names concatenated, extension dropped, a trailing ``_poses``,
   ``_dynamics``, ``_stageii`` or ``_stagei`` removed, spaces → ``_SB_``, ``-`` → ``_SB2_``.
2. An exact key match wins. Otherwise a loose key (lower case, the ``_SB_``/``_SB2_`` tokens and
   all non-alphanumerics removed) is tried, used only where it is unique among the entries.
3. Entries that share a key (SPL lists both ``x.pkl`` and ``x_dynamics.pkl`` for some SSM files)
   take the evaluation split if they disagree: test over validation over train.
4. Raw paths are taken relative to the raw folder; if the raw folder is itself a sub-dataset
   (``--raw AMASS/ACCAD``), its name is tried as the first component too.

Files that match no entry are left out of the store (the prepare report counts them).
"""

from __future__ import annotations

import hashlib
import re
from pathlib import Path, PurePosixPath

from posecast.errors import InputError

__all__ = [
    "DEFAULT_FRACTIONS",
    "hash_fraction",
    "hash_split",
    "carve_validation",
    "split_key",
    "loose_key",
    "SplitLists",
]

DEFAULT_FRACTIONS = (0.90, 0.05, 0.05)  # train, validation, test
_LIST_FILES = {
    "train": ("training_fnames.txt", "train_fnames.txt", "train.txt"),
    "validation": ("validation_fnames.txt", "val_fnames.txt", "validation.txt"),
    "test": ("test_fnames.txt", "test.txt"),
}
_PRIORITY = {"train": 0, "validation": 1, "test": 2}
_SUFFIXES = ("_poses", "_dynamics", "_stageii", "_stagei")


def _strip_ext(path: str) -> PurePosixPath:
    p = PurePosixPath(path.replace("\\", "/"))
    return p.with_suffix("") if p.suffix else p


def hash_fraction(rel_path: str, *, seed: int = 0) -> float:
    """A stable fraction in [0, 1) from ``seed`` and the path (without its extension)."""
    key = f"{seed}:{_strip_ext(rel_path).as_posix()}".encode()
    return int.from_bytes(hashlib.sha1(key).digest()[:8], "big") / 2.0**64


def hash_split(rel_path: str, *, seed: int = 0, fractions: tuple[float, float, float] = DEFAULT_FRACTIONS) -> str:
    """``train`` / ``validation`` / ``test`` from :func:`hash_fraction` and cumulative ``fractions``."""
    if abs(sum(fractions) - 1.0) > 1e-9 or min(fractions) < 0:
        raise ValueError(f"split fractions must be non-negative and sum to 1, got {fractions}")
    h = hash_fraction(rel_path, seed=seed)
    if h < fractions[0]:
        return "train"
    return "validation" if h < fractions[0] + fractions[1] else "test"


def carve_validation(rel_path: str, *, seed: int = 0, fractions: tuple[float, float, float] = DEFAULT_FRACTIONS) -> str:
    """For a file of a given ``train`` folder: ``validation`` for a share val/(train+val) of files, else ``train``."""
    train, val = fractions[0], fractions[1]
    return "validation" if hash_fraction(rel_path, seed=seed) >= train / (train + val) else "train"


def split_key(rel_path: str) -> tuple[str, str]:
    """(sub-dataset, normalized stem) of a list entry or raw path (rule 1 of the module docstring)."""
    parts = _strip_ext(rel_path).parts
    if len(parts) < 2:
        return "", _encode(parts[0] if parts else "")
    return parts[0], _encode("".join(parts[1:]))


def _encode(stem: str) -> str:
    for suffix in _SUFFIXES:
        if stem.endswith(suffix):
            stem = stem[: -len(suffix)]
            break
    return stem.replace(" ", "_SB_").replace("-", "_SB2_")


def loose_key(key: tuple[str, str]) -> tuple[str, str]:
    """Rule 2: lower case, DIP tokens and non-alphanumerics removed."""
    stem = re.sub(r"_SB2?_", "", key[1])
    return key[0].lower(), re.sub(r"[^0-9a-z]", "", stem.lower())


class SplitLists:
    """User split files: ``{training,validation,test}_fnames.txt`` (one relative path a line)."""

    def __init__(self, entries: dict[tuple[str, str], str], source: Path):
        self.source = source
        self.exact = entries
        loose: dict[tuple[str, str], list[str]] = {}
        for key, split in entries.items():
            loose.setdefault(loose_key(key), []).append(split)
        self.loose = {k: v[0] for k, v in loose.items() if len(v) == 1}

    @classmethod
    def from_dir(cls, directory: str | Path) -> SplitLists:
        """Read the list files of ``directory``; raises :class:`InputError` if the folder or every list is missing."""
        directory = Path(directory)
        if not directory.is_dir():
            raise InputError(f"{directory}: split folder not found")
        entries: dict[tuple[str, str], str] = {}
        found = False
        for split, names in _LIST_FILES.items():
            for name in names:
                path = directory / name
                if not path.is_file():
                    continue
                found = True
                try:
                    text = path.read_text()
                except UnicodeDecodeError:
                    raise InputError(f"{path}: not a text file of relative paths (binary content)") from None
                for line in text.splitlines():
                    line = line.strip()
                    if not line or line.startswith("#"):
                        continue
                    key = split_key(line)
                    # SPL's lists hold a few pairs like x.pkl / x_dynamics.pkl that share a key;
                    # if they sit in different splits the evaluation split wins, so nothing
                    # scored can leak into training.
                    if _PRIORITY[split] > _PRIORITY.get(entries.get(key), -1):
                        entries[key] = split
                break
        if not found:
            raise InputError(
                f"{directory}: no split lists (expected training_fnames.txt, validation_fnames.txt, test_fnames.txt)"
            )
        if not entries:
            raise InputError(f"{directory}: the split lists name no files (one relative path a line)")
        return cls(entries, directory)

    def describe_mismatch(self, rel_path: str) -> str:
        """Why nothing matched: a file that found no entry beside an entry of the lists, for the message."""
        dataset, stem = next(iter(self.exact))
        return (
            f"e.g. {rel_path!r} matches no entry of the split lists in {self.source} "
            f"({len(self.exact)} entries such as '{dataset}/{stem}'; entries are matched by their "
            "first folder (the AMASS sub-dataset) and file name)"
        )

    def lookup(self, rel_path: str, *, raw_name: str | None = None) -> str | None:
        """The split of a raw file (relative path), or None where it matches no entry."""
        candidates = [rel_path] + ([f"{raw_name}/{rel_path}"] if raw_name else [])
        for candidate in candidates:
            key = split_key(candidate)
            if key in self.exact:
                return self.exact[key]
        for candidate in candidates:
            split = self.loose.get(loose_key(split_key(candidate)))
            if split is not None:
                return split
        return None

    def __len__(self) -> int:
        return len(self.exact)
