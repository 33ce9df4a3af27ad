"""Skeletons and motion of the stochastic benchmark, built here: HumanEva-I's 15 joints, Human3.6M's 17."""

from __future__ import annotations

import math

import pytest
import torch

from posecast.skeleton import Skeleton, resolve_skeleton

HUMANEVA_PARENTS = [-1, 0, 1, 2, 3, 1, 5, 6, 0, 8, 9, 0, 11, 12, 1]  # docs/skeletons.md
H36M17_PARENTS = [-1, 0, 1, 2, 0, 4, 5, 0, 7, 8, 9, 8, 11, 12, 8, 14, 15]


def _skeleton(name: str, parents: list[int]) -> Skeleton:
    """A positions skeleton: every joint but the root is predicted (14 / 16 joints, D = 42 / 48)."""
    return resolve_skeleton(
        {
            "name": name,
            "joint_names": [f"joint{j}" for j in range(len(parents))],
            "parents": parents,
            "offsets": [[0.0, 0.0, 0.0]] * len(parents),
            "major_joints": list(range(1, len(parents))),
            "composition": "right",
        }
    )


@pytest.fixture(scope="session")
def humaneva_skeleton() -> Skeleton:
    return _skeleton("humaneva15-test", HUMANEVA_PARENTS)


@pytest.fixture(scope="session")
def h36m17_skeleton() -> Skeleton:
    return _skeleton("h36m17-test", H36M17_PARENTS)


def _smooth_windows(batch: int, frames: int, features: int, *, seed: int = 0) -> torch.Tensor:
    """``(batch, frames, features)`` smooth motion (sinusoids of 0.2–1 Hz at 60 Hz, ±0.3), a stand-in for
    root-relative joint positions in metres."""
    g = torch.Generator().manual_seed(seed)
    t = torch.arange(frames, dtype=torch.float32)[None, :, None] / 60.0
    freq = 0.2 + 0.8 * torch.rand(batch, 1, features, generator=g)
    phase = 2 * math.pi * torch.rand(batch, 1, features, generator=g)
    offset = 0.3 * torch.randn(batch, 1, features, generator=g)
    return offset + 0.3 * torch.sin(2 * math.pi * freq * t + phase)


@pytest.fixture(scope="session")
def smooth_windows():
    """``smooth_windows(batch, frames, features, seed=0)``: smooth stand-ins for joint-position windows."""
    return _smooth_windows
