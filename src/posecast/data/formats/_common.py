"""Shared parsing for the per-format readers: one table of floats a file, checked once."""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np

from posecast.data.datasets import TEXT_SUFFIXES
from posecast.errors import InputError, require_file
from posecast.fileio import npz_problem

__all__ = ["read_table", "check_finite", "TEXT_SUFFIXES", "NPZ_SUFFIXES"]

NPZ_SUFFIXES = (".npz",)


def read_table(path: str | Path, *, columns: int | tuple[int, ...], key: str) -> np.ndarray:
    """Read a (T, C) float table from a comma-separated text file or from ``key`` of an ``.npz``.

    ``columns``: the allowed column count(s) C. Returns float32 (T, C), C-contiguous.
    Raises :class:`InputError` (one line naming the file) for a missing file, an unknown suffix,
    a wrong column count, no frames, or NaN/Inf values.
    """
    path = Path(path)
    allowed = (columns,) if isinstance(columns, int) else tuple(columns)
    require_file(path)
    suffix = path.suffix.lower()
    if suffix in TEXT_SUFFIXES:
        table = _read_text(path)
    elif suffix in NPZ_SUFFIXES:
        table = _read_npz(path, key)
    else:
        raise InputError(f"{path}: unsupported file type {suffix!r} (expected .txt or .npz)")
    if table.ndim != 2:
        raise InputError(f"{path}: expected a 2-D table of frames, got shape {table.shape}")
    if table.shape[0] == 0:
        raise InputError(f"{path}: no frames")
    if table.shape[1] not in allowed:
        want = " or ".join(str(c) for c in allowed)
        raise InputError(f"{path}: expected {want} values a frame, got {table.shape[1]}")
    table = np.ascontiguousarray(table, dtype=np.float32)
    check_finite(table, where=path)
    return table


def check_finite(array: np.ndarray, *, where: str | Path) -> None:
    """Raise :class:`InputError` if ``array`` (T, ...) holds NaN or Inf, naming the first bad frame."""
    finite = np.isfinite(array)
    if not finite.all():
        bad = ~finite.reshape(len(array), -1)
        frame = int(np.argmax(bad.any(axis=1)))
        raise InputError(f"{where}: {int(bad.sum())} non-finite values (NaN/Inf), first at frame {frame}")


def _read_text(path: Path) -> np.ndarray:
    # np.loadtxt parses in C and reports a ragged row itself ("the number of columns changed ...").
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # an empty file warns; we report it as "no frames"
            return np.loadtxt(path, delimiter=",", dtype=np.float64, ndmin=2)
    except ValueError as err:
        raise InputError(f"{path}: malformed text table: {str(err).splitlines()[0]}") from None


def _read_npz(path: Path, key: str) -> np.ndarray:
    try:
        with np.load(path, allow_pickle=False) as archive:
            if key not in archive.files:
                raise InputError(f"{path}: no array {key!r} in the archive (has {sorted(archive.files)})")
            table = np.asarray(archive[key])
    except InputError:
        raise
    except Exception as err:  # zipfile.BadZipFile, ValueError for pickled content, OSError, EOFError
        raise InputError(f"{path}: cannot read npz archive: {npz_problem(err)}") from None
    if table.dtype.kind != "f":
        raise InputError(f"{path}: {key!r} holds {table.dtype} values, expected floating-point numbers")
    return table
