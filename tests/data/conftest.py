"""Tiny motion files written by the tests themselves (no real data needed)."""

from __future__ import annotations

import pickle
import struct
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest


def smooth_table(rng: np.random.Generator, frames: int, columns: int, *, scale: float = 0.5) -> np.ndarray:
    """(frames, columns) float32 of slowly varying values in about [-scale, scale]."""
    t = np.arange(frames)[:, None] / 50.0
    freq = rng.uniform(0.2, 1.0, size=columns)
    phase = rng.uniform(0, 2 * np.pi, size=columns)
    return (scale * np.sin(2 * np.pi * freq * t + phase)).astype(np.float32)


def write_txt(path: Path, table: np.ndarray) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    np.savetxt(path, table, delimiter=",", fmt="%.7f")
    return path


def write_npz(path: Path, **arrays) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    np.savez(path, **arrays)
    return path


class _Python2Pickler(pickle._Pickler):
    """Writes bytes as Python 2's ``str`` (SHORT_BINSTRING / BINSTRING), as 3DPW's files hold them."""

    dispatch = dict(pickle._Pickler.dispatch)

    def _save_py2_str(self, obj: bytes):
        if len(obj) < 256:
            self.write(pickle.SHORT_BINSTRING + bytes([len(obj)]) + obj)
        else:
            self.write(pickle.BINSTRING + struct.pack("<i", len(obj)) + obj)
        self.memoize(obj)

    dispatch[bytes] = _save_py2_str


def _py2(value):
    """Strings as latin-1 bytes (Python 2's str), containers walked."""
    if isinstance(value, str):
        return value.encode("latin-1")
    if isinstance(value, dict):
        return {_py2(k): _py2(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_py2(v) for v in value]
    return value


def _write_3dpw(path, people: list[np.ndarray], name="downtown_walking_00"):
    path.parent.mkdir(parents=True, exist_ok=True)
    data = {"sequence": name, "genders": ["m", "f"][: len(people)], "poses_60Hz": people, "betas": [np.zeros(10)]}
    with open(path, "wb") as file:
        _Python2Pickler(file, protocol=2).dump(_py2(data))


@pytest.fixture
def write_3dpw():
    """``write_3dpw(path, people: list of (T, 72))``: a 3DPW sequence file as Python 2 pickled it (protocol 2)."""
    return _write_3dpw


@pytest.fixture
def files() -> SimpleNamespace:
    """The helpers above, for tests: ``files.smooth(rng, T, C)``, ``files.txt(path, table)``,
    ``files.npz(path, **arrays)``.
    """
    return SimpleNamespace(smooth=smooth_table, txt=write_txt, npz=write_npz)


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(0)


@pytest.fixture
def tiny_h36m(tmp_path: Path, rng) -> Path:
    """S1 (train) and S5 (test) walking/eating, sub 1 and 2, as .txt and .npz, 50 fps, 80–121 frames."""
    raw = tmp_path / "h36m_raw"
    for subject in (1, 5):
        for action in ("walking", "eating"):
            for sub in (1, 2):
                table = smooth_table(rng, 80 + 10 * sub + subject, 99)
                if sub == 1:
                    write_txt(raw / f"S{subject}" / f"{action}_{sub}.txt", table)
                else:
                    write_npz(raw / f"S{subject}" / f"{action}_{sub}.npz", expmap=table)
    return raw


@pytest.fixture
def tiny_cmu(tmp_path: Path, rng) -> Path:
    raw = tmp_path / "cmu_raw"
    for split, n in (("train", 2), ("test", 1)):
        for action in ("walking", "running"):
            for k in range(1, n + 1):
                table = smooth_table(rng, 61 + k, 117)
                write_txt(raw / split / action / f"{action}_{k}.txt", table)
    write_npz(raw / "train" / "soccer" / "soccer_1.npz", expmap=smooth_table(rng, 40, 117))
    return raw


@pytest.fixture
def tiny_amass(tmp_path: Path, rng) -> Path:
    """ACCAD-copy layout: train/ and test/ folders of body66 npz and txt files, 120 Hz, ≥ 400 frames."""
    raw = tmp_path / "amass_raw"
    for split, count in (("train", 8), ("test", 2)):
        for k in range(count):
            table = smooth_table(rng, 400 + 7 * k, 66)
            path = raw / split / f"Cat{k % 2}" / f"Cat{k % 2}_{k}"
            if k % 3 == 0:
                write_txt(path.with_suffix(".txt"), table)
            else:
                write_npz(path.with_suffix(".npz"), poses=table)
    write_npz(
        raw / "train" / "Short" / "Short_0.npz", poses=smooth_table(rng, 300, 66)
    )  # 150 frames at 60 fps: dropped
    return raw
