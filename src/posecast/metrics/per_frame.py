"""All per-frame metrics of one evaluation batch, from local rotations of the major joints."""

from __future__ import annotations

import torch

from posecast.errors import InputError
from posecast.metrics.euler import euler_error_batched
from posecast.metrics.kinematic import PCK_THRESHOLDS, joint_angle_error, joint_distances, pck, positional_error
from posecast.rotations import project_to_rotation
from posecast.skeleton import Skeleton

__all__ = ["per_frame_metrics", "full_rotations", "EULER_BATCH"]

#: SPL's evaluation scores consecutive batches of this many samples, each with its own Euler mask.
EULER_BATCH = 256


def full_rotations(rot: torch.Tensor, skeleton: Skeleton) -> torch.Tensor:
    """(N, T, K or J, 3, 3) → (N, T, J, 3, 3): non-major joints and the root set to the identity (SPEC §3)."""
    if rot.shape[-3] == skeleton.num_major:
        full = skeleton.full_from_major(rot)
    elif rot.shape[-3] == skeleton.num_joints:
        full = skeleton.full_from_major(rot[..., list(skeleton.major_joints), :, :])
    else:
        raise InputError(
            f"skeleton {skeleton.name!r} has {skeleton.num_major} major of {skeleton.num_joints} joints, got {rot.shape[-3]} joints"
        )
    # protocol: SPEC §3 — for every metric the root rotation is the identity.
    full[..., 0, :, :] = torch.eye(3, dtype=full.dtype, device=full.device)
    return full


def per_frame_metrics(
    pred: torch.Tensor,
    target: torch.Tensor,
    skeleton: Skeleton,
    *,
    euler_batch: int | None = EULER_BATCH,
    euler_prefixes: tuple[int, ...] = (),
    thresholds=PCK_THRESHOLDS,
) -> dict[str, torch.Tensor]:
    """Per-sample, per-frame metrics.

    Args:
        pred, target: (N, T, K, 3, 3) local rotation matrices of the major joints (or all J joints;
            non-major ones are then replaced by the identity), un-normalized.
        euler_batch: samples per Euler-mask batch (256 in the AMASS protocol; None: one batch).
        euler_prefixes: frame counts t for which the Euler error is also computed as if only the
            first t frames had been predicted (the mask then spans those frames only); returned
            as ``euler@t`` (N, t).
    Returns:
        ``euler``, ``joint_angle``, ``positional``: (N, T) float64; ``pck``: (N, T, R) float32.
    """
    if pred.shape != target.shape:
        raise InputError(f"pred {tuple(pred.shape)} and target {tuple(target.shape)} differ in shape")
    pred = pred.to(torch.float64)
    target = target.to(torch.float64)
    if not (torch.isfinite(pred).all() and torch.isfinite(target).all()):
        raise InputError("pred or target holds NaN or Inf values")
    chunk = euler_batch or max(pred.shape[0], 1)
    names = ["euler", "joint_angle", "positional", "pck", *(f"euler@{t}" for t in euler_prefixes)]
    parts: dict[str, list[torch.Tensor]] = {name: [] for name in names}
    # Batches keep memory bounded and carry the protocol's per-batch Euler mask.
    for begin in range(0, pred.shape[0], chunk):
        # protocol: SPEC §4 — predictions (not targets) are projected to the nearest rotation first.
        p = full_rotations(project_to_rotation(pred[begin : begin + chunk]), skeleton)
        g = full_rotations(target[begin : begin + chunk], skeleton)
        parts["euler"].append(euler_error_batched(p, g))
        for t in euler_prefixes:
            parts[f"euler@{t}"].append(euler_error_batched(p[:, :t], g[:, :t]))
        p_glob, g_glob = skeleton.local_to_global(p), skeleton.local_to_global(g)
        parts["joint_angle"].append(joint_angle_error(p_glob, g_glob, skeleton))
        dist = joint_distances(p_glob, g_glob, skeleton)
        parts["positional"].append(positional_error(dist))
        parts["pck"].append(pck(dist, thresholds))
    return {name: torch.cat(values) for name, values in parts.items()}
