"""per_frame_metrics computes on the major joints alone; it must equal the full-tree reference."""

import pytest
import roma
import torch
from torch.testing import assert_close

from posecast.errors import all_finite
from posecast.metrics import euler_error_batched, per_frame_metrics
from posecast.metrics.kinematic import joint_angle_error, joint_distances, pck, positional_error
from posecast.metrics.per_frame import full_rotations
from posecast.rotations import project_to_rotation
from posecast.skeleton import SKELETON_NAMES, get_skeleton


def _reference(pred, target, skeleton, euler_batch):
    """The metrics as the full tree computes them (every joint, identities included)."""
    p = full_rotations(project_to_rotation(pred.to(torch.float64)), skeleton)
    g = full_rotations(target.to(torch.float64), skeleton)
    p_glob, g_glob = skeleton.local_to_global(p), skeleton.local_to_global(g)
    dist = joint_distances(p_glob, g_glob, skeleton)
    return {
        "euler": torch.cat(
            [euler_error_batched(p[i : i + euler_batch], g[i : i + euler_batch]) for i in range(0, len(p), euler_batch)]
        ),
        "joint_angle": joint_angle_error(p_glob, g_glob, skeleton),
        "positional": positional_error(dist),
        "pck": pck(dist),
    }


@pytest.mark.parametrize("name", SKELETON_NAMES)
@pytest.mark.parametrize("joints", ["major", "all"])
def test_major_tree_equals_the_full_tree(name, joints):
    skeleton = get_skeleton(name)
    torch.manual_seed(0)
    k = skeleton.num_major if joints == "major" else skeleton.num_joints
    target = roma.random_rotmat((7, 5, k), dtype=torch.float64)
    pred = target @ roma.rotvec_to_rotmat(0.2 * torch.randn(7, 5, k, 3, dtype=torch.float64))
    fast = per_frame_metrics(pred, target, skeleton, euler_batch=3)
    ref = _reference(pred, target, skeleton, 3)
    for key in ("euler", "joint_angle", "positional"):
        assert_close(fast[key], ref[key], rtol=1e-12, atol=1e-12)
    assert_close(fast["pck"], ref["pck"])


def test_float32_input_is_scored_in_float64_batches():
    skeleton = get_skeleton("smpl")
    torch.manual_seed(1)
    target = roma.random_rotmat((4, 3, 15), dtype=torch.float32)
    pred = target @ roma.rotvec_to_rotmat(0.1 * torch.randn(4, 3, 15, 3))
    from32 = per_frame_metrics(pred, target, skeleton)
    from64 = per_frame_metrics(pred.double(), target.double(), skeleton)
    for key in ("euler", "joint_angle", "positional"):
        assert from32[key].dtype == torch.float64
        assert torch.equal(from32[key], from64[key])


def test_euler_prefix_uses_the_first_frames_mask():
    skeleton = get_skeleton("smpl")
    torch.manual_seed(2)
    target = roma.random_rotmat((3, 6, 15), dtype=torch.float64)
    pred = target @ roma.rotvec_to_rotmat(0.3 * torch.randn(3, 6, 15, 3, dtype=torch.float64))
    both = per_frame_metrics(pred, target, skeleton, euler_prefixes=(2,))
    short = per_frame_metrics(pred[:, :2], target[:, :2], skeleton)
    assert_close(both["euler@2"], short["euler"], rtol=1e-12, atol=1e-12)


def test_all_finite():
    assert all_finite(torch.ones(3))
    assert all_finite(torch.full((3,), 1e308, dtype=torch.float64))  # the sum overflows, the values do not
    assert not all_finite(torch.tensor([1.0, float("nan")]))
    assert not all_finite(torch.tensor([float("inf"), float("-inf")]))
