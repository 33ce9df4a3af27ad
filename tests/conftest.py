"""Shared fixtures: the real datasets (skipped where absent) and a single torch thread per test run."""

from __future__ import annotations

import os
from pathlib import Path

import pytest
import torch

torch.set_num_threads(1)  # the CI machine has 2 cores; tests stay predictable and light


def _datasets_root() -> Path:
    env = os.environ.get("POSECAST_DATA")
    if env:
        return Path(env)
    return Path(__file__).resolve().parents[1].parent / "shared" / "datasets"


@pytest.fixture(scope="session")
def datasets_dir() -> Path:
    """The real motion-capture folder (../shared/datasets or $POSECAST_DATA); skips where absent."""
    root = _datasets_root()
    if not root.is_dir():
        pytest.skip(f"real datasets not found at {root} (set POSECAST_DATA to the shared/datasets folder)")
    return root


@pytest.fixture(scope="session")
def h36m_dir(datasets_dir: Path) -> Path:
    path = datasets_dir / "h36m_expmap"
    if not (path / "S5").is_dir():
        pytest.skip(f"H3.6M exp-map copy not found at {path}")
    return path
