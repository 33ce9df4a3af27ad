"""HumanEva-I windows of the stochastic benchmark from the staged VideoPose3D file (skipped where absent).

The file is read by posecast's own reader (``posecast.data.formats.videopose3d``: a restricted unpickler, so
nothing in it can run code); the windows are cut here by DLow's rule, written out independently of the
protocol code, so that the metric tests check the kernel against the published numbers on their own.
"""

from __future__ import annotations

import hashlib
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from posecast.data.formats.videopose3d import read_positions_3d as _read

HUMANEVA_FILE = Path("humaneva15") / "data_3d_humaneva15.npz"


def read_positions_3d(path: Path) -> dict:
    """``{subject: {sequence: float32 (T, 15, 3)}}`` of the staged file, in the file's order."""
    return _read(path, joints=15)


def dlow_windows(data: dict, subjects, excluded, *, t_his: int, t_pred: int) -> SimpleNamespace:
    """DLow's windows: root subtracted and dropped, starts ``range(0, L − t_his − t_pred, t_his)``, chunks
    shorter than t_his + t_pred dropped; subjects and sequences in the file's order."""
    total, keys, windows = t_his + t_pred, [], []
    for subject in subjects:
        for name, seq in data[subject].items():
            if (subject, name) in excluded or seq.shape[0] < total:
                continue
            rel = (seq[:, 1:] - seq[:, :1]).reshape(seq.shape[0], -1)  # (L, 3·(J − 1)) float32
            for start in range(0, seq.shape[0] - total, t_his):
                keys.append((subject, name, start))
                windows.append(rel[start : start + total])
    windows = np.stack(windows)  # (N, t_his + t_pred, D)
    fingerprint = hashlib.sha256("".join(f"{s},{q},{b}\n" for s, q, b in keys).encode()).hexdigest()
    return SimpleNamespace(keys=keys, seed=windows[:, :t_his], future=windows[:, t_his:], fingerprint=fingerprint)


def humaneva_windows(path: Path, split: str = "test") -> SimpleNamespace:
    """humaneva-dlow's test (188) or train (181) windows, 15 → 60 frames, D = 42."""
    data = read_positions_3d(path)
    if split == "test":
        subjects, excluded = ("Validate/S1", "Validate/S2", "Validate/S3"), {("Validate/S3", "Walking 1 chunk4")}
    else:
        subjects = ("Train/S1", "Train/S2", "Train/S3")
        excluded = {("Train/S3", "Walking 1 chunk0"), ("Train/S3", "Walking 1 chunk2")}
    return dlow_windows(data, subjects, excluded, t_his=15, t_pred=60)


@pytest.fixture(scope="session")
def humaneva_file(datasets_dir: Path) -> Path:
    path = datasets_dir / HUMANEVA_FILE
    if not path.is_file():
        pytest.skip(f"HumanEva-I positions not found at {path}")
    return path


@pytest.fixture(scope="session")
def humaneva_test(humaneva_file: Path) -> SimpleNamespace:
    return humaneva_windows(humaneva_file, "test")


@pytest.fixture(scope="session")
def humaneva_train(humaneva_file: Path) -> SimpleNamespace:
    return humaneva_windows(humaneva_file, "train")
