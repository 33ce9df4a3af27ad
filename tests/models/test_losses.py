"""The training objectives (posecast.training.losses) on hand-computed values."""

from __future__ import annotations

import math

import pytest
import torch

from posecast.rotations import expmap_to_quat
from posecast.training.losses import (
    LOSSES,
    euler_loss,
    joint_wise_loss,
    mse_loss,
    no_loss,
    position_loss,
    position_velocity_loss,
)


def test_joint_wise_loss_sums_joint_norms_and_averages_frames():
    target = torch.tensor([[[3.0, 4.0, 0.0, 0.0, 0.0, 1.0], [0.0, 0.0, 0.0, 6.0, 8.0, 0.0]]])  # (1, 2, 2·3)
    pred = torch.zeros_like(target)
    # frame 1: 5 + 1, frame 2: 0 + 10 → mean 8
    torch.testing.assert_close(joint_wise_loss(pred, target, joint_size=3), torch.tensor(8.0))
    # as two joints of 3 values, not three of 2: a different number
    assert not math.isclose(joint_wise_loss(pred, target, joint_size=2).item(), 8.0)


def test_joint_wise_loss_has_a_finite_gradient_at_zero_error():
    pred = torch.zeros(1, 2, 6, requires_grad=True)
    joint_wise_loss(pred, torch.zeros(1, 2, 6), joint_size=3).backward()
    assert torch.isfinite(pred.grad).all()


def test_mse_loss():
    pred, target = torch.tensor([[[1.0, 2.0]]]), torch.tensor([[[0.0, 0.0]]])
    torch.testing.assert_close(mse_loss(pred, target, joint_size=2), torch.tensor(2.5))


def _quat(axis: int, angle: float) -> torch.Tensor:
    expmap = torch.zeros(3, dtype=torch.float64)
    expmap[axis] = angle
    return expmap_to_quat(expmap)


def test_euler_loss_on_hand_computed_rotations():
    identity = _quat(0, 0.0)
    about_z = _quat(2, 0.5)  # Euler zyx (x, y, z) = (0, 0, 0.5)
    pred = torch.stack([about_z, identity]).reshape(1, 1, 8)
    target = torch.stack([identity, identity]).reshape(1, 1, 8)
    # joint 1 differs by 0.5 in one of its three angles, joint 2 not at all: 0.5 / 6
    torch.testing.assert_close(euler_loss(pred, target, joint_size=4), torch.tensor(0.5 / 6, dtype=torch.float64))


def test_euler_loss_wraps_the_difference():
    pred = _quat(0, 3.0).reshape(1, 1, 4)
    target = _quat(0, -3.0).reshape(1, 1, 4)
    expected = (2 * math.pi - 6.0) / 3  # 6 rad apart is 2π − 6 the short way
    torch.testing.assert_close(euler_loss(pred, target), torch.tensor(expected, dtype=torch.float64))


def test_euler_loss_needs_quaternions():
    with pytest.raises(ValueError, match="joint_size 4"):
        euler_loss(torch.zeros(1, 1, 6), torch.zeros(1, 1, 6), joint_size=3)


def test_losses_by_name():
    assert {
        "joint_wise": joint_wise_loss,
        "mse": mse_loss,
        "euler": euler_loss,
        "position": position_loss,
        "position_velocity": position_velocity_loss,
        "none": no_loss,
    } == LOSSES


def test_the_loss_none_is_zero_whatever_pred_holds():
    """A model whose extra_loss is its whole objective (HumanMAC's pred: DCT coefficients, not frames)."""
    pred = torch.randn(4, 10, 42, requires_grad=True)
    loss = no_loss(pred, torch.randn(4, 10, 42), joint_size=3)
    assert loss.shape == () and float(loss) == 0.0 and loss.dtype == pred.dtype


def test_position_loss_is_the_mean_joint_distance():
    """LTD's and HisRep's objective: joint distances 5 and 0 (frame 1), 13 and 1 (frame 2) → mean 19 / 4."""
    pred = torch.zeros(1, 2, 6)
    target = torch.tensor([[[3.0, 4.0, 0.0, 0.0, 0.0, 0.0], [12.0, 0.0, 5.0, 0.0, 1.0, 0.0]]])
    torch.testing.assert_close(position_loss(pred, target), torch.tensor(19 / 4))
    with pytest.raises(ValueError, match="joint_size 3"):
        position_loss(pred, target, joint_size=2)


def test_position_velocity_loss_by_hand():
    # one joint, two frames: errors (3, 4, 0) and (0, 0, 0) → distances 5 and 0; velocity error
    # (−3, −4, 0) → 5. Mean distance 2.5 + mean velocity distance 5 (siMLPe's objective, docs/models/simlpe.md#presets).
    pred = torch.tensor([[[3.0, 4.0, 0.0], [1.0, 1.0, 1.0]]])
    target = torch.tensor([[[0.0, 0.0, 0.0], [1.0, 1.0, 1.0]]])
    torch.testing.assert_close(position_velocity_loss(pred, target, joint_size=3), torch.tensor(7.5))
    # a single frame has no velocity term
    torch.testing.assert_close(position_velocity_loss(pred[:, :1], target[:, :1], joint_size=3), torch.tensor(5.0))
    with pytest.raises(ValueError, match="joint_size 3"):
        position_velocity_loss(torch.zeros(1, 2, 9), torch.zeros(1, 2, 9), joint_size=9)
