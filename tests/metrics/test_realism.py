"""Bone-length spread, by hand: a chain of three joints whose bones have known lengths in every sample and frame."""

from __future__ import annotations

import math

import pytest
import torch

from posecast.metrics import bone_length_spread, bone_lengths

PARENTS = [-1, 0, 1]  # root → a → b


def chain(first: float, second: float) -> torch.Tensor:
    """Joints at the origin, along x by ``first``, then along y by ``second``: bones of those lengths."""
    return torch.tensor([[0.0, 0.0, 0.0], [first, 0.0, 0.0], [first, second, 0.0]])


def test_bone_lengths_are_the_distances_to_the_parents():
    torch.testing.assert_close(bone_lengths(chain(3.0, 4.0), PARENTS), torch.tensor([3.0, 4.0]))
    diagonal = torch.tensor([[1.0, 1.0, 1.0], [2.0, 3.0, 3.0], [2.0, 3.0, 3.0]])
    torch.testing.assert_close(bone_lengths(diagonal, PARENTS), torch.tensor([3.0, 0.0]))


def test_a_rigid_body_has_no_spread_however_it_moves():
    body = chain(0.3, 0.4)
    angles = torch.linspace(0, 3, 7)
    rotations = torch.stack(
        [
            torch.tensor([[math.cos(a), -math.sin(a), 0.0], [math.sin(a), math.cos(a), 0.0], [0.0, 0.0, 1.0]])
            for a in angles
        ]
    )
    moving = (body @ rotations.transpose(1, 2)).view(7, 1, 3, 3) + torch.randn(7, 1, 1, 3)  # 7 samples, 1 frame
    assert float(bone_length_spread(moving, PARENTS)) == pytest.approx(0.0, abs=1e-6)


def test_the_spread_is_the_population_std_of_each_bone_then_the_mean_over_bones():
    # 2 samples × 2 frames; first bone lengths 1, 1, 1, 3 (std √0.75), second 2, 2, 4, 4 (std 1)
    positions = torch.stack(
        [torch.stack([chain(1.0, 2.0), chain(1.0, 2.0)]), torch.stack([chain(1.0, 4.0), chain(3.0, 4.0)])]
    )  # (2, 2, 3, 3)
    expected = (math.sqrt(0.75) + 1.0) / 2
    assert float(bone_length_spread(positions, PARENTS)) == pytest.approx(expected)
    per_sample = bone_length_spread(positions, PARENTS, dims=(1,))  # over frames only
    torch.testing.assert_close(per_sample, torch.tensor([0.0, (1.0 + 0.0) / 2]))
    assert bone_length_spread(positions, PARENTS, dims=()).shape == (2, 2)


def test_bad_shapes_and_axes_are_refused():
    with pytest.raises(ValueError, match=r"\(\.\.\., 3, 3\) for 3 parents"):
        bone_lengths(torch.zeros(2, 4, 3), PARENTS)
    with pytest.raises(ValueError, match="dims"):
        bone_length_spread(torch.zeros(2, 3, 3), PARENTS, dims=(1,))
