"""Joint-angle, positional and PCK metrics on the full skeleton."""

from __future__ import annotations

import torch

from posecast.rotations import geodesic_angle
from posecast.skeleton import Skeleton

__all__ = ["joint_angle_error", "positional_error", "joint_distances", "pck", "PCK_THRESHOLDS"]

#: PCK thresholds ρ in thigh units (docs/protocols/rotation.md#the-metrics).
PCK_THRESHOLDS = (0.001, 0.005, 0.01, 0.02, 0.05, 0.1, 0.15, 0.2, 0.3)


def joint_angle_error(pred_global: torch.Tensor, target_global: torch.Tensor, skeleton: Skeleton) -> torch.Tensor:
    """(N, T, J, 3, 3) **global** rotations → (N, T): mean over major joints of the geodesic angle."""
    angles = geodesic_angle(pred_global, target_global)  # (N, T, J)
    return angles[..., list(skeleton.major_joints)].mean(-1)


def joint_distances(pred_global: torch.Tensor, target_global: torch.Tensor, skeleton: Skeleton) -> torch.Tensor:
    """(N, T, J, 3, 3) **global** rotations → (N, T, K) Euclidean distance of each major joint's position."""
    major = list(skeleton.major_joints)
    diff = (
        skeleton.positions_from_global(pred_global)[..., major, :]
        - skeleton.positions_from_global(target_global)[..., major, :]
    )
    return diff.norm(dim=-1)


def positional_error(distances: torch.Tensor) -> torch.Tensor:
    """(N, T, K) joint distances → (N, T) mean over the major joints."""
    return distances.mean(-1)


def pck(distances: torch.Tensor, thresholds=PCK_THRESHOLDS) -> torch.Tensor:
    """(N, T, K) joint distances → (N, T, len(thresholds)) fraction of joints within each threshold.

    Computed in float32 as the original evaluation does (docs/protocols/rotation.md#the-metrics).
    """
    # protocol: docs/protocols/rotation.md#the-metrics — float32 distances against float32 thresholds.
    rho = torch.tensor(thresholds, dtype=torch.float32, device=distances.device)
    within = distances.to(torch.float32)[..., None] <= rho  # (N, T, K, R)
    return within.to(torch.float32).mean(-2)
