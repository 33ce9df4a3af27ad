"""The flat network vector: round trips for each representation, continuity, Martinez rows."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from posecast.data.features import (
    expmap_rows_to_joints,
    feature_size,
    from_features,
    joints_to_expmap_rows,
    to_features,
)
from posecast.rotations import expmap_to_rotmat
from posecast.skeleton import SKELETON_NAMES, get_skeleton


def _expmap(seed: int, skeleton: str, b=2, t=6) -> torch.Tensor:
    g = torch.Generator().manual_seed(seed)
    j = get_skeleton(skeleton).num_joints
    return (torch.rand(b, t, j, 3, generator=g, dtype=torch.float64) - 0.5) * 2.5  # angles up to ~2.2 rad


@pytest.mark.parametrize("skeleton", SKELETON_NAMES)
@pytest.mark.parametrize(("rep", "d"), [("rotmat", 9), ("quat", 4), ("expmap", 3)])
def test_round_trip(skeleton, rep, d):
    skel = get_skeleton(skeleton)
    x = _expmap(1, skeleton)
    feats = to_features(x, skel, rep)
    assert feats.shape == (2, 6, skel.num_major * d) == (2, 6, feature_size(skeleton, rep))
    rot = from_features(feats, skeleton, rep)
    assert rot.shape == (2, 6, skel.num_major, 3, 3)
    torch.testing.assert_close(rot, expmap_to_rotmat(x[:, :, list(skel.major_joints)]))


def test_quaternions_sign_continuous_and_normalized():
    x = torch.zeros(1, 40, 24, 3, dtype=torch.float64)
    x[0, :, 1, 2] = torch.linspace(0, 6.0, 40)  # a rotation through π: the raw quaternion would flip
    q = to_features(x, "smpl", "quat").reshape(1, 40, 15, 4)
    dots = (q[:, 1:] * q[:, :-1]).sum(-1)
    assert (dots > 0).all()
    scaled = to_features(x, "smpl", "quat") * 3.0  # unnormalized network output
    torch.testing.assert_close(
        from_features(scaled, "smpl", "quat"), from_features(q.reshape(1, 40, 60), "smpl", "quat")
    )


def test_rotmat_is_not_projected_and_errors():
    feats = torch.ones(1, 1, 135)
    np.testing.assert_array_equal(from_features(feats, "smpl", "rotmat").numpy(), np.ones((1, 1, 15, 3, 3)))
    with pytest.raises(ValueError, match="expected 15 × 4 = 60 features"):
        from_features(feats, "smpl", "quat")
    with pytest.raises(ValueError, match="unknown representation"):
        to_features(torch.zeros(1, 1, 24, 3), "smpl", "euler")
    with pytest.raises(ValueError, match=r"expected \(..., T, 32, 3\)"):
        to_features(torch.zeros(1, 1, 24, 3), "h36m", "expmap")


def test_martinez_rows_round_trip():
    rows = np.arange(2 * 5 * 99, dtype=np.float32).reshape(2, 5, 99)
    joints = expmap_rows_to_joints(rows)
    assert joints.shape == (2, 5, 32, 3)
    np.testing.assert_array_equal(joints[1, 2, 7], rows[1, 2, 24:27])  # joint j at 3+3j
    np.testing.assert_array_equal(joints_to_expmap_rows(joints, root_position=rows[..., :3]), rows)
    back = joints_to_expmap_rows(torch.from_numpy(joints))
    assert isinstance(back, torch.Tensor) and (back[..., :3] == 0).all()
    torch.testing.assert_close(back[..., 3:], torch.from_numpy(rows[..., 3:]))
