import math

import numpy as np
import pytest
import torch
from torch.testing import assert_close

from posecast.metrics import (
    PCK_THRESHOLDS,
    auc,
    auc_threshold_count,
    euler_error_batched,
    euler_error_per_sample,
    per_frame_metrics,
    until,
)
from posecast.rotations import expmap_to_rotmat
from posecast.skeleton import get_skeleton


def rx(angles) -> torch.Tensor:
    a = torch.as_tensor(angles, dtype=torch.float64)
    return expmap_to_rotmat(torch.stack([a, torch.zeros_like(a), torch.zeros_like(a)], -1))


def test_euler_keeps_only_varying_target_dimensions():
    # (N=2, T=2, J=2): joint 0 turns about x in the target; joint 1 is the identity in the target
    # (its std is 0, so it is not scored) but wrong in the prediction.
    target = torch.stack([rx([[0.1, 0.2], [0.3, 0.4]]), rx(torch.zeros(2, 2))], dim=2)
    pred = torch.stack([rx([[0.2, 0.3], [0.4, 0.5]]), rx(torch.full((2, 2), 0.7))], dim=2)
    err = euler_error_batched(pred, target)
    assert_close(err, torch.full((2, 2), 0.1, dtype=torch.float64))


def test_euler_is_one_norm_over_joints_not_a_mean():
    target = torch.stack([rx([[0.1, 0.2]]), rx([[0.5, 0.1]])], dim=2)  # (1, 2, 2, 3, 3)
    pred = torch.stack([rx([[0.4, 0.5]]), rx([[0.9, 0.5]])], dim=2)  # errors 0.3 and 0.4
    assert_close(euler_error_batched(pred, target), torch.full((1, 2), 0.5, dtype=torch.float64))


def test_euler_mask_per_batch_of_samples():
    # sample 0 varies about x, sample 1 is still: together the x-dimension is kept; in batches of
    # one sample, sample 1 scores nothing.
    target = rx([[0.1, 0.2], [0.3, 0.3]])[:, :, None]
    pred = rx([[0.1, 0.2], [0.6, 0.6]])[:, :, None]
    assert_close(euler_error_batched(pred, target), torch.tensor([[0, 0], [0.3, 0.3]], dtype=torch.float64))
    assert_close(euler_error_batched(pred, target, batch_size=1), torch.zeros(2, 2, dtype=torch.float64))


def test_srnn_euler_zeroes_root_and_masks_per_sample():
    # joint 0 is the root: never scored; joint 1 varies in sample 0 only.
    target = torch.stack([rx([[0.1, 0.5], [0.2, 0.9]]), rx([[0.1, 0.2], [0.3, 0.3]])], dim=2)
    pred = torch.stack([rx([[0.9, 0.9], [0.9, 0.9]]), rx([[0.3, 0.4], [0.0, 0.0]])], dim=2)
    err = euler_error_per_sample(pred, target)
    assert_close(err, torch.tensor([[0.2, 0.2], [0.0, 0.0]], dtype=torch.float64))


def test_joint_angle_positional_pck_hand_solved():
    smpl = get_skeleton("smpl")
    a = 0.4
    target = torch.eye(3, dtype=torch.float64).expand(1, 1, 15, 3, 3).clone()
    pred = target.clone()
    pred[:, :, 0] = rx([[a]])[0, 0]  # major joint 0 = SMPL joint 1 (l_hip)
    m = per_frame_metrics(pred, target, smpl)
    # global error a at l_hip and at its major descendant l_knee (4); 15 major joints
    assert m["joint_angle"].item() == pytest.approx(2 * a / 15, abs=1e-12)
    off = np.asarray(smpl.offsets[4])
    d = 2 * math.sin(a / 2) * math.hypot(off[1], off[2])  # the knee's chord about the x axis
    assert m["positional"].item() == pytest.approx(d / 15, abs=1e-12)
    expected_pck = torch.tensor([14 / 15 if rho < d else 1.0 for rho in PCK_THRESHOLDS], dtype=torch.float32)
    assert_close(m["pck"][0, 0], expected_pck)
    assert m["pck"].dtype == torch.float32 and m["euler"].dtype == torch.float64


def test_root_children_have_zero_positional_error():
    smpl = get_skeleton("smpl")
    torch.manual_seed(0)
    import roma

    target = roma.random_rotmat((2, 3, 15), dtype=torch.float64)
    pred = roma.random_rotmat((2, 3, 15), dtype=torch.float64)
    from posecast.metrics.per_frame import full_rotations

    pos_p = smpl.forward_kinematics(full_rotations(pred, smpl))
    pos_t = smpl.forward_kinematics(full_rotations(target, smpl))
    assert_close(pos_p[..., [1, 2, 3], :], pos_t[..., [1, 2, 3], :])


def test_prediction_is_projected_but_target_is_not():
    smpl = get_skeleton("smpl")
    import roma

    torch.manual_seed(3)
    target = roma.random_rotmat((1, 2, 15), dtype=torch.float64)
    scaled = 1.7 * target  # not a rotation; its projection is the target itself
    m = per_frame_metrics(scaled, target, smpl)
    assert m["joint_angle"].abs().max() < 1e-7 and m["positional"].abs().max() < 1e-7


def test_auc_threshold_counts_and_values():
    assert [auc_threshold_count(t) for t in (3, 5, 6, 11, 12, 17, 18, 60)] == [6, 6, 7, 7, 8, 8, 9, 9]
    assert auc(np.ones(9), PCK_THRESHOLDS, 60) == pytest.approx(1.0)
    # PCK rising linearly with ρ over the first 6 thresholds: area = mean of end points
    rho = np.asarray(PCK_THRESHOLDS)
    values = rho / rho[5]
    area = np.trapezoid(values[:6], rho[:6]) / (rho[5] - rho[0])
    assert auc(values, PCK_THRESHOLDS, 3) == pytest.approx(area)
    assert auc(values, PCK_THRESHOLDS, 3) == pytest.approx((values[0] + values[5]) / 2)


def test_until_sums_frames_and_averages_pck():
    per_frame = {
        "euler": np.array([1.0, 2.0, 3.0, 4.0]),
        "joint_angle": np.array([0.1, 0.2, 0.3, 0.4]),
        "positional": np.array([1.0, 1.0, 1.0, 1.0]),
        "pck": np.stack([np.full(9, 1.0), np.full(9, 0.5), np.full(9, 0.0), np.full(9, 0.0)]),
    }
    row = until(per_frame, 3, PCK_THRESHOLDS)
    assert row["euler"] == pytest.approx(6.0)
    assert row["joint_angle"] == pytest.approx(0.6)
    assert row["positional"] == pytest.approx(3.0)
    assert row["auc"] == pytest.approx(0.5)
    with pytest.raises(ValueError, match="beyond"):
        until(per_frame, 5, PCK_THRESHOLDS)
