"""Conversions between rotation representations.

Shape contract: any leading shape ``(...)``; exp-maps are ``(..., 3)``, rotation matrices
``(..., 3, 3)``, quaternions ``(..., 4)`` **w first**. float32 and float64, differentiable.
roma does the work; this module fixes posecast's quaternion convention (roma is x, y, z, w).
:func:`expmap_to_rotmat` alone is written here, with roma's formula, so the commands that need only
Rodrigues (the positions of every 3D-protocol window) never import roma (its import loads
``torch._dynamo``: about a second of CPU and 70 MB); tests/rotations checks it equals roma's bit for bit.
"""

from __future__ import annotations

import torch

from posecast.rotations.sizes import REPRESENTATION_SIZES

__all__ = [
    "expmap_to_rotmat",
    "rotmat_to_expmap",
    "quat_to_rotmat",
    "rotmat_to_quat",
    "expmap_to_quat",
    "quat_to_expmap",
    "quat_multiply",
    "quat_normalize",
    "quat_continuous",
    "convert",
]


def _roma():
    """roma, imported on first use: its import pulls in ``torch._dynamo`` (about 1 s of every command's start)."""
    import roma

    return roma


_SMALL_ANGLE = 1e-6  # roma's threshold: below it the first-order expansion ``I + [e]×``


def expmap_to_rotmat(expmap: torch.Tensor) -> torch.Tensor:
    """(..., 3) axis-angle → (..., 3, 3) rotation matrix (Rodrigues)."""
    theta = torch.norm(expmap, dim=-1)  # (...)
    ex, ey, ez = expmap.movedim(-1, 0).contiguous()  # (...) each
    return torch.stack(rodrigues_components(ex, ey, ez, theta), dim=-1).unflatten(-1, (3, 3))


def rodrigues_components(
    ex: torch.Tensor, ey: torch.Tensor, ez: torch.Tensor, theta: torch.Tensor
) -> list[torch.Tensor]:
    """The nine entries (row-major) of the rotation matrices of exp-maps given as component tensors of
    one shape, ``theta`` their norms (``torch.norm(expmap, dim=-1)``).

    The operations of ``roma.rotvec_to_rotmat``, one by one (the same values to the last bit), on
    contiguous component vectors: the axis divides by the angle clamped at 1e-6, and angles below 1e-6
    take the first-order ``I + [e]×`` instead (so the gradient is finite at 0).
    """
    clamped = torch.clamp_min(theta, _SMALL_ANGLE)
    kx, ky, kz = ex / clamped, ey / clamped, ez / clamped
    sin, one_minus_cos = torch.sin(theta), 1 - torch.cos(theta)
    xs, ys, zs = kx * sin, ky * sin, kz * sin
    xyc, xzc, yzc = kx * ky * one_minus_cos, kx * kz * one_minus_cos, ky * kz * one_minus_cos
    xxc, yyc, zzc = kx * kx * one_minus_cos, ky * ky * one_minus_cos, kz * kz * one_minus_cos
    # fmt: off
    rows = [1 - yyc - zzc, xyc - zs, xzc + ys,
            xyc + zs, 1 - xxc - zzc, -xs + yzc,
            xzc - ys, xs + yzc, 1 - xxc - yyc]
    small = theta < _SMALL_ANGLE
    if small.any():
        one = torch.ones_like(ex)
        first_order = [one, -ez, ey,
                       ez, one, -ex,
                       -ey, ex, one]
        rows = [torch.where(small, f, r) for f, r in zip(first_order, rows)]
    # fmt: on
    return rows


def rotmat_to_expmap(rotmat: torch.Tensor) -> torch.Tensor:
    """(..., 3, 3) rotation matrix → (..., 3) axis-angle with angle in [0, π]."""
    return _roma().rotmat_to_rotvec(rotmat)


def quat_to_rotmat(quat: torch.Tensor) -> torch.Tensor:
    """(..., 4) unit quaternion (w, x, y, z) → (..., 3, 3)."""
    return _roma().unitquat_to_rotmat(_roma().quat_wxyz_to_xyzw(quat))


def rotmat_to_quat(rotmat: torch.Tensor) -> torch.Tensor:
    """(..., 3, 3) → (..., 4) unit quaternion (w, x, y, z)."""
    return _roma().quat_xyzw_to_wxyz(_roma().rotmat_to_unitquat(rotmat))


def expmap_to_quat(expmap: torch.Tensor) -> torch.Tensor:
    """(..., 3) axis-angle → (..., 4) unit quaternion (w, x, y, z)."""
    return _roma().quat_xyzw_to_wxyz(_roma().rotvec_to_unitquat(expmap))


def quat_to_expmap(quat: torch.Tensor) -> torch.Tensor:
    """(..., 4) unit quaternion (w, x, y, z) → (..., 3) axis-angle."""
    return _roma().unitquat_to_rotvec(_roma().quat_wxyz_to_xyzw(quat))


def quat_multiply(q: torch.Tensor, r: torch.Tensor) -> torch.Tensor:
    """Hamilton product ``q ⊗ r`` of (..., 4) quaternions, w first (not necessarily unit)."""
    xyzw = _roma().quat_product(_roma().quat_wxyz_to_xyzw(q), _roma().quat_wxyz_to_xyzw(r))
    return _roma().quat_xyzw_to_wxyz(xyzw)


def quat_normalize(quat: torch.Tensor, eps: float = 1e-8) -> torch.Tensor:
    """Scale (..., 4) quaternions to unit norm."""
    return quat / quat.norm(dim=-1, keepdim=True).clamp_min(eps)


def quat_continuous(quat: torch.Tensor, dim: int = -3) -> torch.Tensor:
    """Make a quaternion sequence sign-continuous along the time axis ``dim``.

    Each frame takes the sign whose dot product with the (already fixed) previous frame is
    positive (docs/representations.md#the-representations). Default layout (..., T, J, 4): time is axis -3.
    A frame's sign flips when the dot products with the previous frame are negative an odd
    number of times up to it, so one cumulative product fixes the whole sequence.
    """
    dim = dim % quat.dim()
    q = quat.movedim(dim, 0)
    dots = (q[1:] * q[:-1]).sum(dim=-1, keepdim=True)
    flips = torch.where(dots < 0, -1.0, 1.0).to(q.dtype)
    signs = torch.cat([torch.ones_like(flips[:1]), torch.cumprod(flips, dim=0)], dim=0)
    return (q * signs).movedim(0, dim)


_TO_ROTMAT = {
    "rotmat": lambda x: x.unflatten(-1, (3, 3)),
    "quat": quat_to_rotmat,
    "expmap": expmap_to_rotmat,
}
_FROM_ROTMAT = {
    "rotmat": lambda r: r.flatten(-2),
    "quat": rotmat_to_quat,
    "expmap": rotmat_to_expmap,
}


def convert(x: torch.Tensor, src: str, dst: str) -> torch.Tensor:
    """Convert per-joint vectors ``(..., D_src)`` of representation ``src`` to ``dst``.

    Representations are ``rotmat`` (9, row-major), ``quat`` (4, w first), ``expmap`` (3).
    A quaternion result is not made sign-continuous; use :func:`quat_continuous` for sequences.
    """
    for rep in (src, dst):
        if rep not in REPRESENTATION_SIZES:
            raise ValueError(f"unknown representation {rep!r}; expected one of {sorted(REPRESENTATION_SIZES)}")
    if x.shape[-1] != REPRESENTATION_SIZES[src]:
        raise ValueError(f"{src} vectors have {REPRESENTATION_SIZES[src]} values, got last dimension {x.shape[-1]}")
    if src == dst:
        return x
    if {src, dst} == {"expmap", "quat"}:  # direct, skips a matrix round trip
        return expmap_to_quat(x) if src == "expmap" else quat_to_expmap(x)
    return _FROM_ROTMAT[dst](_TO_ROTMAT[src](x))
