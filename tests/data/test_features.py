"""The flat network vector: round trips for each representation, continuity."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from posecast.data.features import (
    expmap_positions_mm,
    feature_size,
    features_to_positions,
    from_features,
    to_features,
)
from posecast.rotations import expmap_to_rotmat
from posecast.skeleton import REPRESENTATIONS, SKELETON_NAMES, get_skeleton


def _expmap(seed: int, skeleton: str, b=2, t=6) -> torch.Tensor:
    g = torch.Generator().manual_seed(seed)
    j = get_skeleton(skeleton).num_joints
    return (torch.rand(b, t, j, 3, generator=g, dtype=torch.float64) - 0.5) * 2.5  # angles up to ~2.2 rad


@pytest.mark.parametrize("skeleton", SKELETON_NAMES)
@pytest.mark.parametrize("rep", list(REPRESENTATIONS))
def test_round_trip(skeleton, rep):
    """Rotations come back as the major joints' matrices; positions (``xyz``, metres) as FK's in mm."""
    skel = get_skeleton(skeleton)
    x = _expmap(1, skeleton)
    feats = to_features(x, skel, rep)
    joints = skel.modelled_joints(rep)
    assert feats.shape == (2, 6, len(joints) * REPRESENTATIONS[rep]) == (2, 6, feature_size(skeleton, rep))
    if rep == "xyz":
        mm = skel.positions_mm(expmap_to_rotmat(x))[:, :, list(joints)]
        torch.testing.assert_close(features_to_positions(feats, skeleton, rep), mm)
        return
    rot = from_features(feats, skeleton, rep)
    assert rot.shape == (2, 6, len(joints), 3, 3)
    torch.testing.assert_close(rot, expmap_to_rotmat(x[:, :, list(joints)]))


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


@pytest.mark.parametrize("name", SKELETON_NAMES)
def test_positions_of_distinct_frames_equal_frame_by_frame(name):
    """Overlapping windows share frames; computing each distinct frame once changes no value."""
    skeleton = get_skeleton(name)
    gen = torch.Generator().manual_seed(0)
    frames = torch.randn(7, skeleton.num_joints, 3, generator=gen)
    windows = torch.stack([frames[i : i + 4] for i in range(4)])  # (4, 4, J, 3), frames shared between windows
    expected = skeleton.positions_mm(expmap_to_rotmat(windows.to(torch.float64)))
    got = expmap_positions_mm(windows, skeleton)
    assert got.shape == (4, 4, skeleton.num_joints, 3) and got.dtype == torch.float64
    assert torch.equal(got, expected)


def test_distinct_frames_are_exact_even_when_keys_collide(monkeypatch):
    """The frames are found by one key a frame; a key shared by different frames falls back to the exact
    comparison, so the positions stay those of each frame."""
    from posecast.data import features

    skeleton = get_skeleton("h36m")
    gen = torch.Generator().manual_seed(1)
    frames = torch.randn(9, 32, 3, generator=gen)
    windows = torch.stack([frames[i : i + 5] for i in range(5)])  # (5, 5, J, 3), shared frames
    expected = skeleton.positions_mm(expmap_to_rotmat(windows.to(torch.float64)))
    distinct, back = features._distinct_frames(windows.reshape(-1, 32, 3))
    assert len(distinct) == 9 and torch.equal(distinct[back], windows.reshape(-1, 32, 3))
    monkeypatch.setattr(features, "_frame_keys", lambda flat: torch.zeros(len(flat), dtype=torch.float64))
    distinct, back = features._distinct_frames(windows.reshape(-1, 32, 3))
    assert len(distinct) == 9 and torch.equal(distinct[back], windows.reshape(-1, 32, 3))
    assert torch.equal(expmap_positions_mm(windows, skeleton), expected)
    xyz = to_features(windows, skeleton, "xyz")
    torch.testing.assert_close(
        features_to_positions(xyz, skeleton, "xyz"), expected[..., list(skeleton.position_joints), :].float()
    )
