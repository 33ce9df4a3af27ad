"""MPJPE of the 3D-joint protocols (docs/protocols/mpjpe.md#mpjpe), and the one completion of a positions prediction
from the truth that scoring, ``render`` and ``view`` share."""

from __future__ import annotations

import torch

from posecast.errors import InputError
from posecast.skeleton import Skeleton

__all__ = ["complete_positions", "mpjpe"]


def complete_positions(pred: torch.Tensor, truth: torch.Tensor, skeleton: Skeleton) -> torch.Tensor:
    """Positions of every joint (..., J, 3) from a prediction and the truth, in any one unit.

    ``pred`` (..., P or J, 3): only its ``skeleton.position_joints`` count (of J joints, the others
    are ignored). ``truth`` (..., J, 3), or (..., P, 3) of the position joints only: the other
    joints are then unknown and set to the origin, the same in every completion of that truth, so
    they score 0. The predicted joints are written into a copy of the truth and the coinciding
    joints copied from their twins (docs/protocols/mpjpe.md#mpjpe).
    """
    joints = list(skeleton.position_joints)
    counts = (len(joints), skeleton.num_joints)
    for name, x in (("pred", pred), ("truth", truth)):
        if x.shape[-1:] != (3,) or x.shape[-2] not in counts:
            raise InputError(f"{name} must have shape (..., {counts[0]} or {counts[1]}, 3), got {tuple(x.shape)}")
    if pred.shape[-2] == skeleton.num_joints:
        pred = pred[..., joints, :]
    if truth.shape[-2] == skeleton.num_joints:
        full = truth.clone()
    else:
        full = truth.new_zeros(*truth.shape[:-2], skeleton.num_joints, 3)
    # protocol: docs/protocols/mpjpe.md#mpjpe — predictions into a copy of the 32 (38) true joints; twins copied.
    full[..., joints, :] = pred.to(full.dtype)
    if skeleton.coinciding:
        dst, src = zip(*skeleton.coinciding)
        full[..., list(dst), :] = full[..., list(src), :]
    return full


def mpjpe(pred: torch.Tensor, target: torch.Tensor, skeleton: Skeleton) -> tuple[torch.Tensor, torch.Tensor]:
    """Predicted positions (N, T, P or J, 3) against the true ones (N, T, J or P, 3) → per-frame
    errors ``(all_joints, predicted_joints)``, each (N, T).

    The first is what the published tables report: the distance between
    :func:`complete_positions` and the truth, averaged over all J joints (the never-predicted ones
    count with error 0, the copied ones again). The second is the mean over the P predicted joints
    only. A truth of the P joints only is completed the same way (from itself). Computed in the dtype
    the two promote to (a float32 prediction of a float64 truth: float64), in pieces of windows (the
    completed copies stay small).
    """
    if pred.dim() > 2 and len(pred) > _PIECE:
        parts = [mpjpe(p, t, skeleton) for p, t in zip(pred.split(_PIECE), target.split(_PIECE))]
        return torch.cat([a for a, _ in parts]), torch.cat([b for _, b in parts])
    full_truth = target if target.shape[-2] == skeleton.num_joints else complete_positions(target, target, skeleton)
    distance = (complete_positions(pred, full_truth, skeleton) - full_truth).norm(dim=-1)  # (N, T, J)
    return distance.mean(-1), distance[..., list(skeleton.position_joints)].mean(-1)


_PIECE = 256  # windows at a time in mpjpe (each its own distances: the values of the whole batch)
