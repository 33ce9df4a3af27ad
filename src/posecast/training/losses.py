"""Training objectives on flat features ``(B, T, K·M)``; every one is ``loss(pred, target, *, joint_size)``."""

from __future__ import annotations

from collections.abc import Callable

import torch

from posecast.rotations import quat_to_euler_zyx, wrap_angle

__all__ = [
    "joint_wise_loss",
    "mse_loss",
    "euler_loss",
    "position_loss",
    "position_velocity_loss",
    "no_loss",
    "LOSSES",
]


def joint_wise_loss(pred: torch.Tensor, target: torch.Tensor, *, joint_size: int) -> torch.Tensor:
    """SPL's joint-wise loss: mean over batch and time of the sum over joints of each joint's L2 error
    (docs/models/spl.md#training-recipe)."""
    error = (pred - target).unflatten(-1, (-1, joint_size))  # (B, T, K, M)
    return torch.linalg.vector_norm(error, dim=-1).sum(-1).mean()


def mse_loss(pred: torch.Tensor, target: torch.Tensor, *, joint_size: int | None = None) -> torch.Tensor:
    """Mean squared error over every value (the baselines' objective); ``joint_size`` is unused."""
    return (pred - target).square().mean()


def euler_loss(pred: torch.Tensor, target: torch.Tensor, *, joint_size: int = 4) -> torch.Tensor:
    """QuaterNet's objective: mean |wrap(Euler_zyx(q̂) − Euler_zyx(q))| over quaternions (w first)."""
    if joint_size != 4:
        raise ValueError(f"euler_loss needs quaternions (joint_size 4), got joint_size {joint_size}")
    # eps keeps asin's gradient finite at gimbal lock; 1e-6 is inside float32's resolution near 1.
    pred_euler = quat_to_euler_zyx(pred.unflatten(-1, (-1, 4)), eps=1e-6)  # (B, T, K, 3)
    target_euler = quat_to_euler_zyx(target.unflatten(-1, (-1, 4)), eps=1e-6)
    return wrap_angle(pred_euler - target_euler).abs().mean()


def position_loss(pred: torch.Tensor, target: torch.Tensor, *, joint_size: int = 3) -> torch.Tensor:
    """LTD's and HisRepItself's objective (docs/models/gcn.md#ltd): mean over joints and frames of the L2 distance."""
    if joint_size != 3:
        raise ValueError(f"position_loss needs 3D positions (joint_size 3), got joint_size {joint_size}")
    return torch.linalg.vector_norm(pred.unflatten(-1, (-1, 3)) - target.unflatten(-1, (-1, 3)), dim=-1).mean()


def position_velocity_loss(pred: torch.Tensor, target: torch.Tensor, *, joint_size: int = 3) -> torch.Tensor:
    """siMLPe's objective on joint positions (docs/models/simlpe.md#presets): mean over joints and frames of the L2
    distance, plus the same on the frame-to-frame differences of the predicted frames (in the features' unit: metres for
    ``xyz`` without normalization)."""
    if joint_size != 3:
        raise ValueError(f"position_velocity_loss needs 3D positions (joint_size 3), got joint_size {joint_size}")
    pred, target = pred.unflatten(-1, (-1, 3)), target.unflatten(-1, (-1, 3))  # (B, T, K, 3)
    loss = torch.linalg.vector_norm(pred - target, dim=-1).mean()
    if pred.shape[-3] > 1:  # velocities need two frames
        loss = loss + torch.linalg.vector_norm(pred.diff(dim=-3) - target.diff(dim=-3), dim=-1).mean()
    return loss


def no_loss(pred: torch.Tensor, target: torch.Tensor, *, joint_size: int | None = None) -> torch.Tensor:
    """Zero: the objective of a model whose ``extra_loss`` is its whole loss (a VAE, DLow's mapping, a
    diffusion model), which sets ``default_loss = "none"``. ``pred`` need not be frames (HumanMAC's is its
    denoiser's output over DCT coefficients); it is not read."""
    return torch.zeros((), dtype=pred.dtype, device=pred.device)


LOSSES: dict[str, Callable[..., torch.Tensor]] = {
    "joint_wise": joint_wise_loss,
    "mse": mse_loss,
    "euler": euler_loss,
    "position": position_loss,
    "position_velocity": position_velocity_loss,
    "none": no_loss,
}
