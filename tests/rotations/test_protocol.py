import math

import numpy as np
import pytest
import roma
import torch
from torch.testing import assert_close

from posecast.rotations import (
    expmap_to_rotmat,
    geodesic_angle,
    project_to_rotation,
    quat_to_euler_zyx,
    rotmat_to_euler_martinez,
    wrap_angle,
)


def _martinez_reference(r: np.ndarray) -> np.ndarray:
    """Martinez's rotmat2euler, written out scalar by scalar from docs/protocols/rotation.md#the-metrics."""
    if r[0, 2] in (1.0, -1.0):
        e3 = 0.0
        delta = math.atan2(r[0, 1], r[0, 2])
        if r[0, 2] == -1:
            return np.array([e3 + delta, math.pi / 2, e3])
        return np.array([-e3 + delta, -math.pi / 2, e3])
    e2 = -math.asin(r[0, 2])
    c = math.cos(e2)
    return np.array([math.atan2(r[1, 2] / c, r[2, 2] / c), e2, math.atan2(r[0, 1] / c, r[0, 0] / c)])


def test_martinez_euler_matches_scalar_reference():
    torch.manual_seed(0)
    rot = roma.random_rotmat(200).double()
    ours = rotmat_to_euler_martinez(rot).numpy()
    ref = np.stack([_martinez_reference(r) for r in rot.numpy()])
    np.testing.assert_allclose(ours, ref, atol=1e-12)


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_martinez_euler_gimbal_lock(sign):
    # R[0, 2] = ±1 exactly: a rotation of ∓90° about y (column form R = Ry(θ): R[0,2] = sin θ)
    theta = sign * math.pi / 2
    r = torch.tensor([[0.0, 0.0, sign], [0.0, 1.0, 0.0], [-sign, 0.0, 0.0]], dtype=torch.float64)
    assert r[0, 2] == sign
    assert_close(rotmat_to_euler_martinez(r), torch.tensor(_martinez_reference(r.numpy())))
    assert rotmat_to_euler_martinez(r)[1].item() == pytest.approx(-theta)


def test_identity_euler_is_zero():
    assert_close(rotmat_to_euler_martinez(torch.eye(3, dtype=torch.float64)), torch.zeros(3, dtype=torch.float64))


def test_projection_equals_svd_formula_and_handles_reflections():
    torch.manual_seed(1)
    m = roma.random_rotmat(500).double() + 0.2 * torch.randn(500, 3, 3, dtype=torch.float64)
    m[:50] = -m[:50]  # det < 0: the SVD path with det(UVᵀ) = −1
    m[50] = 0.0  # singular
    u, _, vh = torch.linalg.svd(m)
    d = torch.ones(500, 3, dtype=torch.float64)
    d[:, 2] = torch.linalg.det(u @ vh)
    expected = u @ torch.diag_embed(d) @ vh
    ours = project_to_rotation(m)
    assert_close(ours[51:], expected[51:], atol=1e-9, rtol=0)
    assert_close(ours[:50], expected[:50], atol=1e-9, rtol=0)
    assert (torch.linalg.det(ours) > 0.999).all()
    r = roma.random_rotmat(3, dtype=torch.float64)
    assert_close(project_to_rotation(r), r, atol=1e-14, rtol=0)


def test_geodesic_angle_values_and_small_angle_rule():
    for angle in (0.3, 1.0, 3.0):
        r = expmap_to_rotmat(torch.tensor([0.0, angle, 0.0], dtype=torch.float64))
        assert geodesic_angle(r, torch.eye(3, dtype=torch.float64)).item() == pytest.approx(angle, abs=1e-7)
    tiny = expmap_to_rotmat(torch.tensor([5e-6, 0.0, 0.0], dtype=torch.float64))
    assert geodesic_angle(tiny, torch.eye(3, dtype=torch.float64)).item() == 0.0  # OpenCV's rule
    small = expmap_to_rotmat(torch.tensor([2e-5, 0.0, 0.0], dtype=torch.float64))
    assert geodesic_angle(small, torch.eye(3, dtype=torch.float64)).item() == pytest.approx(2e-5, rel=1e-3)


def test_quat_to_euler_zyx_recomposes():
    torch.manual_seed(2)
    q = torch.nn.functional.normalize(roma.quat_xyzw_to_wxyz(roma.random_unitquat(50)).double(), dim=-1)
    x, y, z = quat_to_euler_zyx(q).unbind(-1)

    def axis(a, i):
        e = torch.zeros(*a.shape, 3, dtype=a.dtype)
        e[..., i] = a
        return expmap_to_rotmat(e)

    recomposed = axis(z, 2) @ axis(y, 1) @ axis(x, 0)
    assert_close(recomposed, roma.unitquat_to_rotmat(roma.quat_wxyz_to_xyzw(q)))


def test_wrap_angle_range():
    a = torch.tensor([-math.pi, math.pi, 3 * math.pi, -3.5 * math.pi, 0.1], dtype=torch.float64)
    w = wrap_angle(a)
    assert_close(w, torch.tensor([math.pi, math.pi, math.pi, 0.5 * math.pi, 0.1], dtype=torch.float64))
    assert (w > -math.pi).all() and (w <= math.pi).all()
