"""posecast.data.rows: the one reading of flat pose rows, for every preset skeleton."""

from __future__ import annotations

import numpy as np
import pytest
import roma
import torch

from posecast.data.rows import (
    ROTATION_TOLERANCE,
    check_rotations,
    expmap_joints_to_rows,
    infer_rep,
    raw_row_size,
    rows_to_expmap_joints,
    rows_to_rotations,
)
from posecast.errors import InputError
from posecast.rotations import REPRESENTATION_SIZES, convert
from posecast.skeleton import SKELETON_NAMES, get_skeleton


@pytest.fixture(params=SKELETON_NAMES)
def skeleton(request):
    return get_skeleton(request.param)


def _rotations(shape, seed=0) -> torch.Tensor:
    torch.manual_seed(seed)
    return roma.random_rotmat(shape, dtype=torch.float64)


def test_raw_rows_round_trip(skeleton):
    j = skeleton.num_joints
    rows = np.arange(2 * 5 * raw_row_size(skeleton), dtype=np.float32).reshape(2, 5, -1)
    joints = rows_to_expmap_joints(rows, skeleton=skeleton)
    assert joints.shape == (2, 5, j, 3)
    np.testing.assert_array_equal(joints[1, 2, 7], rows[1, 2, 24:27])  # joint i at columns 3+3i … 5+3i
    np.testing.assert_array_equal(rows_to_expmap_joints(rows[..., 3:], skeleton=skeleton), joints)
    np.testing.assert_array_equal(expmap_joints_to_rows(joints, root_position=rows[..., :3]), rows)
    back = expmap_joints_to_rows(torch.from_numpy(joints))
    assert isinstance(back, torch.Tensor) and (back[..., :3] == 0).all()
    torch.testing.assert_close(back[..., 3:], torch.from_numpy(rows[..., 3:]))
    with pytest.raises(InputError, match=rf"seed has 7 values a frame.*\(N, T, {j}, 3\)"):
        rows_to_expmap_joints(np.zeros((1, 2, 7)), skeleton=skeleton, name="seed")


def test_every_count_names_one_representation(skeleton):
    for rep, d in REPRESENTATION_SIZES.items():
        assert infer_rep(skeleton.num_major * d, skeleton=skeleton) == rep
        assert infer_rep(skeleton.num_joints * d, skeleton=skeleton) == rep
    assert infer_rep(raw_row_size(skeleton), skeleton=skeleton) == "expmap"
    with pytest.raises(InputError, match="pred has 7 values a frame"):
        infer_rep(7, skeleton=skeleton, name="pred")


@pytest.mark.parametrize("rep", list(REPRESENTATION_SIZES))
def test_every_layout_gives_the_same_rotations(skeleton, rep):
    """K·D, J·D (and for exp-maps the raw rows) of the same poses → the same rotations, inferred or named."""
    major = _rotations((2, 3, skeleton.num_major))
    full = skeleton.full_from_major(major)
    expected = {skeleton.num_major: major, skeleton.num_joints: full}
    layouts = [convert(x.flatten(-2), "rotmat", rep).flatten(-2) for x in (major, full)]
    if rep == "expmap":
        layouts.append(expmap_joints_to_rows(layouts[1].unflatten(-1, (-1, 3)), root_position=torch.ones(2, 3, 3)))
    for rows in layouts:
        for given in (rep, None):
            rot = rows_to_rotations(rows.numpy(), skeleton=skeleton, rep=given)
            assert rot.dtype == torch.float64
            torch.testing.assert_close(rot, expected[rot.shape[-3]], atol=1e-9, rtol=0)


def test_rotation_matrices_keep_float32():
    skeleton = get_skeleton("smpl")
    rows = _rotations((2, 3, 15)).flatten(-3).float()
    assert rows_to_rotations(rows, skeleton=skeleton, rep="rotmat").dtype == torch.float32
    assert rows_to_rotations(rows, skeleton=skeleton, rep=None).dtype == torch.float32


def test_quaternions_are_normalized_and_zero_ones_refused():
    skeleton = get_skeleton("smpl")
    quat = convert(_rotations((1, 2, 15)).flatten(-2), "rotmat", "quat")
    torch.testing.assert_close(
        rows_to_rotations(3 * quat.flatten(-2), skeleton=skeleton, rep="quat"),
        rows_to_rotations(quat.flatten(-2), skeleton=skeleton, rep="quat"),
    )
    quat[0, 1, 4] = 0
    with pytest.raises(InputError, match="pred holds zero-norm quaternions"):
        rows_to_rotations(quat.flatten(-2), skeleton=skeleton, rep="quat", name="pred")


def test_truth_must_be_rotations_within_the_tolerance():
    skeleton = get_skeleton("smpl")
    rot = _rotations((2, 3, 15))
    off = rot * (1 + 0.4 * ROTATION_TOLERANCE)  # |RᵀR − I| ≈ 0.8e-3: inside
    rows_to_rotations(off.flatten(-3), skeleton=skeleton, rep="rotmat", truth=True)
    for bad in (rot * (1 + ROTATION_TOLERANCE), rot * torch.tensor([1.0, 1.0, -1.0], dtype=rot.dtype)):
        rows = bad.flatten(-3)
        with pytest.raises(InputError, match="target is not made of rotation matrices"):
            rows_to_rotations(rows, skeleton=skeleton, rep="rotmat", name="target", truth=True)
        rows_to_rotations(rows, skeleton=skeleton, rep="rotmat", name="pred")  # a network's raw output need not be
    check_rotations(torch.eye(3).expand(4, 3, 3), "eye")


@pytest.mark.parametrize(
    ("rows", "rep", "message"),
    [
        (np.zeros((1, 2, 135), dtype=np.int64), "rotmat", "^pred holds int64 values, expected floating-point"),
        (np.full((1, 2, 135), np.nan), "rotmat", "^pred holds NaN or Inf"),
        (np.zeros((1, 2, 135)), "quat", r"^pred has 135 values a frame; smpl quat takes 60 \(major joints\) or 96 "),
        (np.zeros((1, 2, 135)), "euler", "unknown representation 'euler'"),
        (np.zeros((1, 2, 74)), None, "^pred has 74 values a frame; smpl takes"),
    ],
    ids=["integers", "nan", "size", "unknown-rep", "uninferable"],
)
def test_bad_rows_name_the_array_and_the_problem(rows, rep, message):
    with pytest.raises(InputError, match=message):
        rows_to_rotations(rows, skeleton=get_skeleton("smpl"), rep=rep, name="pred")
