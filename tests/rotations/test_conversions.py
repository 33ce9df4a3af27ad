import math

import pytest
import roma
import torch
from torch.testing import assert_close

from posecast.rotations import (
    convert,
    expmap_to_quat,
    expmap_to_rotmat,
    quat_continuous,
    quat_multiply,
    quat_to_expmap,
    quat_to_rotmat,
    rotmat_to_expmap,
    rotmat_to_quat,
)

SHAPES = [(), (5,), (2, 3, 4)]
DTYPES = [torch.float32, torch.float64]


def _random_expmap(shape, dtype, max_angle=3.0):
    axis = torch.nn.functional.normalize(torch.randn(*shape, 3, dtype=torch.float64), dim=-1)
    angle = torch.rand(*shape, 1, dtype=torch.float64) * max_angle
    return (axis * angle).to(dtype)


@pytest.mark.parametrize("shape", SHAPES)
@pytest.mark.parametrize("dtype", DTYPES)
def test_round_trips(shape, dtype):
    torch.manual_seed(0)
    e = _random_expmap(shape, dtype)
    tol = dict(atol=1e-5, rtol=1e-5) if dtype == torch.float32 else dict(atol=1e-10, rtol=1e-10)
    assert_close(rotmat_to_expmap(expmap_to_rotmat(e)), e, **tol)
    assert_close(quat_to_expmap(expmap_to_quat(e)), e, **tol)
    assert_close(quat_to_rotmat(rotmat_to_quat(expmap_to_rotmat(e))), expmap_to_rotmat(e), **tol)
    for src in ("rotmat", "quat", "expmap"):
        x = convert(e, "expmap", src)
        assert x.dtype == dtype and x.shape == (*shape, {"rotmat": 9, "quat": 4, "expmap": 3}[src])
        assert_close(convert(x, src, "expmap"), e, **tol)


def test_quaternion_is_w_first_and_rotation_about_z():
    e = torch.tensor([0.0, 0.0, math.pi / 2], dtype=torch.float64)
    q = expmap_to_quat(e)
    assert_close(q, torch.tensor([math.cos(math.pi / 4), 0, 0, math.sin(math.pi / 4)], dtype=torch.float64))
    # a quarter turn about z takes x to y (column-vector convention)
    assert_close(
        expmap_to_rotmat(e) @ torch.tensor([1.0, 0, 0], dtype=torch.float64),
        torch.tensor([0.0, 1, 0], dtype=torch.float64),
    )


def test_quat_multiply_matches_matrix_product():
    torch.manual_seed(1)
    q, r = roma.quat_xyzw_to_wxyz(roma.random_unitquat(7)), roma.quat_xyzw_to_wxyz(roma.random_unitquat(7))
    assert_close(quat_to_rotmat(quat_multiply(q, r)), quat_to_rotmat(q) @ quat_to_rotmat(r))
    # hand-computed: i ⊗ j = k
    i, j = torch.tensor([0.0, 1, 0, 0]), torch.tensor([0.0, 0, 1, 0])
    assert_close(quat_multiply(i, j), torch.tensor([0.0, 0, 0, 1]))


def test_quat_continuous_flips_to_positive_dot():
    torch.manual_seed(2)
    q = roma.quat_xyzw_to_wxyz(roma.random_unitquat((3, 1)))  # (T=3, J=1, 4) close frames
    q = torch.cat([q[:1], q[:1] * 0.99 + 0.01 * q[1:2], q[:1]], 0)
    q = torch.nn.functional.normalize(q, dim=-1)
    flipped = q * torch.tensor([1.0, -1.0, -1.0]).view(3, 1, 1)
    fixed = quat_continuous(flipped[None], dim=1)[0]
    assert_close(fixed, q)
    assert ((fixed[1:] * fixed[:-1]).sum(-1) > 0).all()


def test_gradients_finite_at_zero_and_near_pi():
    for angle in (0.0, 1e-8, math.pi - 1e-6):
        e = torch.tensor([angle, 0.0, 0.0], dtype=torch.float64, requires_grad=True)
        for fn in (expmap_to_rotmat, expmap_to_quat):
            (g,) = torch.autograd.grad(fn(e).sum(), e)
            assert torch.isfinite(g).all(), (fn.__name__, angle)


def test_gradcheck():
    e = _random_expmap((4,), torch.float64).requires_grad_()
    assert torch.autograd.gradcheck(lambda x: convert(x, "expmap", "quat"), (e,))
    assert torch.autograd.gradcheck(lambda x: convert(x, "expmap", "rotmat"), (e,))


def test_unknown_representation_and_wrong_size():
    with pytest.raises(ValueError, match="unknown representation"):
        convert(torch.zeros(3), "euler", "quat")
    with pytest.raises(ValueError, match="4 values"):
        convert(torch.zeros(3), "quat", "rotmat")


@pytest.mark.parametrize("dtype", DTYPES)
def test_expmap_to_rotmat_is_romas_rodrigues_bit_for_bit(dtype):
    """posecast's Rodrigues (written out so that computing positions never imports roma) gives roma's
    values exactly, small-angle branch included, for any leading shape."""
    torch.manual_seed(3)
    for shape in [(), (7,), (4, 5, 6)]:
        e = _random_expmap(shape, dtype)
        e.view(-1, 3)[::3] *= 1e-7  # below roma's 1e-6 threshold: the first-order branch
        e.view(-1, 3)[::5] = 0.0
        got = expmap_to_rotmat(e)
        assert got.shape == (*shape, 3, 3) and got.dtype == dtype
        assert torch.equal(got, roma.rotvec_to_rotmat(e))
    e = _random_expmap((6,), torch.float64).requires_grad_()
    (g,) = torch.autograd.grad(expmap_to_rotmat(e).sum(), e)
    (expected,) = torch.autograd.grad(roma.rotvec_to_rotmat(e).sum(), e)
    assert_close(g, expected)
