"""Rotation functions that evaluation protocols and losses need exactly as the original code had them.

Shape contract as in :mod:`posecast.rotations.conversions`: any leading shape.
"""

from __future__ import annotations

import math

import torch

from posecast.rotations.conversions import _roma

__all__ = [
    "project_to_rotation",
    "project_components",
    "euler_martinez_components",
    "geodesic_angle_components",
    "rotation_defects",
    "rotmat_to_euler_martinez",
    "geodesic_angle",
    "quat_to_euler_zyx",
    "wrap_angle",
]


def project_to_rotation(matrix: torch.Tensor, *, max_iterations: int = 30) -> torch.Tensor:
    """Nearest rotation ``U diag(1, 1, det(UVᵀ)) Vᵀ`` of (..., 3, 3) matrices (docs/protocols/rotation.md#the-metrics).

    Where ``det M > 0`` the answer is the orthogonal polar factor ``UVᵀ``, which Newton's iteration
    ``R ← (R + R⁻ᵀ) / 2`` reaches to machine precision in a few steps, several times faster than
    a batched SVD. Matrices with ``det M ≤ 0`` or that did not converge go through the SVD.
    """
    # protocol: docs/protocols/rotation.md#the-metrics — predictions (never targets) are projected before any metric.
    if matrix.numel() == 0:
        return matrix.clone()
    # Component-major layout (9, M): each entry of the 3×3 blocks is one contiguous vector, so the
    # cofactors and products below are plain vector operations (several times faster than on
    # (..., 3, 3) views).
    m = matrix.reshape(-1, 9).T.contiguous()
    return project_components(m, max_iterations=max_iterations).T.reshape(matrix.shape)


def project_components(m: torch.Tensor, *, max_iterations: int = 30) -> torch.Tensor:
    """:func:`project_to_rotation` of (9, M) row-major 3×3 blocks, one component a row, in that layout."""
    tol = 1e-12 if m.dtype == torch.float64 else 1e-6
    r, det_matrix, settled = m, None, False
    for _ in range(max_iterations):
        cof, det = _cofactors_by_component(r)
        det_matrix = det if det_matrix is None else det_matrix
        nxt = torch.addcdiv(r, cof, det).mul_(0.5)
        # a singular matrix turns NaN; it goes through the SVD below and must not stop the others
        step = (nxt - r).abs_().nan_to_num_(0.0).amax()
        r = nxt
        if not bool(step > tol):
            settled = True
            break
    # Every finite column moved by at most tol: R ≈ R⁻ᵀ, so it is orthogonal to ~tol and only the
    # determinant and the non-finite (singular) columns are left to check.
    if settled:
        converged = (det_matrix > 0) & torch.isfinite(r.sum(0))  # a NaN or Inf entry makes its column's sum one
    else:
        converged = (det_matrix > 0) & (_orthogonality_error(r) < 100 * tol)
    if bool(converged.all()):
        return r
    bad = ~converged
    r = r.clone()
    r[:, bad] = _roma().special_procrustes(m[:, bad].T.reshape(-1, 3, 3)).reshape(-1, 9).T
    return r


def _cofactors_by_component(m: torch.Tensor, *, rows: int = 3) -> tuple[torch.Tensor, torch.Tensor]:
    """(9, M) row-major 3×3 blocks → their cofactor matrices (9, M) and determinants (M,).

    ``rows=1`` computes the first cofactor row alone (3, M): all the determinant needs."""
    blocks = m.view(3, 3, -1)
    cof = m.new_empty(rows, 3, m.shape[-1])
    for i in range(rows):  # cofactor row i = row i+1 × row i+2 (cyclically): a → b × c, b → c × a, c → a × b
        u, v = blocks[(i + 1) % 3], blocks[(i + 2) % 3]
        for j in range(3):
            k, n = (j + 1) % 3, (j + 2) % 3
            torch.mul(u[k], v[n], out=cof[i, j]).addcmul_(u[n], v[k], value=-1)
    return cof.view(3 * rows, -1), (blocks[0] * cof[0]).sum(0)


def rotation_defects(matrix: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """(..., 3, 3) → (largest |RᵀR − I| entry, determinant), each (...): how far from rotations they are."""
    m = matrix.reshape(-1, 9).T.contiguous()
    return _orthogonality_error(m).reshape(matrix.shape[:-2]), _cofactors_by_component(m, rows=1)[1].reshape(
        matrix.shape[:-2]
    )


def _orthogonality_error(m: torch.Tensor) -> torch.Tensor:
    """(9, M) row-major 3×3 blocks → (M,) largest |RᵀR − I| entry."""
    rows = m.reshape(3, 3, -1)  # [row k, column, M]
    error = None
    for i in range(3):
        for j in range(i, 3):  # RᵀR is symmetric
            entry = (rows[:, i] * rows[:, j]).sum(0) - (1.0 if i == j else 0.0)  # Σ_k R_ki R_kj − δ_ij
            error = entry.abs() if error is None else torch.maximum(error, entry.abs())
    return error


def rotmat_to_euler_martinez(rotmat: torch.Tensor) -> torch.Tensor:
    """(..., 3, 3) → (..., 3) Euler angles ``(e1, e2, e3)`` exactly as Martinez's ``rotmat2euler``.

    Gimbal lock (``R[0,2] = ±1`` exactly) follows the original's special case: ``e3 = 0``,
    ``e2 = -π/2`` for +1 and ``+π/2`` for −1, ``e1 = atan2(R[0,1], R[0,2])`` (docs/protocols/rotation.md#the-metrics).
    """
    return euler_martinez_components(rotmat.movedim((-2, -1), (0, 1))).movedim(0, -1)


def euler_martinez_components(r: torch.Tensor) -> torch.Tensor:
    """:func:`rotmat_to_euler_martinez` of rotations given component-first, (3, 3, ...) → (3, ...)."""
    r02 = r[0, 2]
    locked = (r02 == 1) | (r02 == -1)
    # protocol: docs/protocols/rotation.md#the-metrics — the regular branch divides by cos(e2) as the original does; at
    # the lock the division is by zero, so it is evaluated on a safe stand-in and replaced below.
    safe_r02 = torch.where(locked, torch.zeros_like(r02), r02)
    e2 = -torch.asin(safe_r02)
    cos_e2 = torch.cos(e2)
    e1 = torch.atan2(r[1, 2] / cos_e2, r[2, 2] / cos_e2)
    e3 = torch.atan2(r[0, 1] / cos_e2, r[0, 0] / cos_e2)
    if bool(locked.any()):
        half_pi = torch.full_like(r02, math.pi / 2)
        e1 = torch.where(locked, torch.atan2(r[0, 1], r02), e1)
        e2 = torch.where(locked, torch.where(r02 == -1, half_pi, -half_pi), e2)
        e3 = torch.where(locked, torch.zeros_like(e3), e3)
    return torch.stack([e1, e2, e3])


def geodesic_angle(rot_a: torch.Tensor, rot_b: torch.Tensor) -> torch.Tensor:
    """Angle (rad) of ``rot_a rot_bᵀ`` for (..., 3, 3) rotations → (...).

    Follows OpenCV's ``Rodrigues``: ``acos`` of the clamped cosine, and exactly 0 where the sine
    term is below 1e-5 and the cosine is positive (docs/protocols/rotation.md#the-metrics).
    """
    return geodesic_angle_components(rot_a.movedim((-2, -1), (0, 1)), rot_b.movedim((-2, -1), (0, 1)))


def geodesic_angle_components(a: torch.Tensor, b: torch.Tensor) -> torch.Tensor:
    """:func:`geodesic_angle` of rotations given component-first, (3, 3, ...) each → (...)."""
    d = a[:, None, 0] * b[None, :, 0]  # d[i, j] = Σ_l a[i, l] b[j, l]: the entries of a bᵀ
    d.addcmul_(a[:, None, 1], b[None, :, 1]).addcmul_(a[:, None, 2], b[None, :, 2])
    cos = ((d[0, 0] + d[1, 1] + d[2, 2] - 1) / 2).clamp(-1.0, 1.0)
    axis = torch.stack([d[2, 1] - d[1, 2], d[0, 2] - d[2, 0], d[1, 0] - d[0, 1]])
    sin = 0.5 * axis.square().sum(0).sqrt()
    angle = torch.acos(cos)
    # protocol: docs/protocols/rotation.md#the-metrics — OpenCV returns a zero vector for tiny rotations.
    return torch.where((sin < 1e-5) & (cos > 0), torch.zeros_like(angle), angle)


def quat_to_euler_zyx(quat: torch.Tensor, eps: float = 0.0) -> torch.Tensor:
    """(..., 4) unit quaternions (w first) → (..., 3) angles ``(x, y, z)`` of ``R = Rz(z) Ry(y) Rx(x)``.

    The decomposition QuaterNet's loss uses. ``eps`` keeps ``asin`` away from ±1 so its
    gradient stays finite.
    """
    w, x, y, z = quat.unbind(-1)
    roll = torch.atan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    pitch = torch.asin((2 * (w * y - x * z)).clamp(-1 + eps, 1 - eps))
    yaw = torch.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    return torch.stack([roll, pitch, yaw], dim=-1)


def wrap_angle(angle: torch.Tensor) -> torch.Tensor:
    """Wrap angles to (−π, π]."""
    wrapped = torch.remainder(angle + math.pi, 2 * math.pi) - math.pi  # [−π, π)
    return torch.where(wrapped == -math.pi, torch.full_like(wrapped, math.pi), wrapped)
