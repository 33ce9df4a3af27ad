"""MPJPE of the 3D-joint protocols (SPEC §7, §9): mean per-joint position error in mm."""

from __future__ import annotations

import torch

from posecast.skeleton import Skeleton

__all__ = ["mpjpe"]


def mpjpe(pred: torch.Tensor, target: torch.Tensor, skeleton: Skeleton) -> tuple[torch.Tensor, torch.Tensor]:
    """Predicted positions (N, T, P, 3) of ``skeleton.position_joints`` against all joints' true
    positions (N, T, J, 3) → per-frame errors ``(all_joints, predicted_joints)``, each (N, T).

    The first is what the published tables report: the predictions are written into a copy of the
    truth, coinciding joints copied from their twins, and the distance averaged over all J joints
    (the never-predicted ones count with error 0, the copied ones again). The second is the mean
    over the P predicted joints only.
    """
    joints = list(skeleton.position_joints)
    # protocol: SPEC §7, §9 — predictions into a copy of the 32 (38) true joints; twins copied.
    full = target.clone()
    full[..., joints, :] = pred
    if skeleton.coinciding:
        dst, src = zip(*skeleton.coinciding)
        full[..., list(dst), :] = full[..., list(src), :]
    distance = (full - target).norm(dim=-1)  # (N, T, J)
    return distance.mean(-1), distance[..., joints].mean(-1)
