"""Constant-velocity baseline: every joint keeps its last frame-to-frame change.

Positions (``xyz``) continue their last displacement, ``x_{t+k} = x_t + k (x_t − x_{t−1})``; rotations
their last relative rotation, ``R_{t+k} = R_t Δ^k`` with ``Δ = R_{t−1}ᵀ R_t`` (Δ^k by scaling Δ's
rotation vector). The features must be un-normalized (a parameter-free baseline runs with the
identity normalizer).
"""

from __future__ import annotations

import torch

from posecast.models.registry import register_model
from posecast.models.zero_velocity import ZeroVelocity
from posecast.rotations import convert

__all__ = ["ConstantVelocity"]


@register_model("constant_velocity", baseline=True)
class ConstantVelocity(ZeroVelocity):
    """No parameters; a one-frame seed has no velocity and gives zero-velocity."""

    def predict(self, seed: torch.Tensor, num_frames: int) -> torch.Tensor:
        if seed.shape[1] < 2:
            return super().predict(seed, num_frames)
        self._check(seed)
        last = seed[:, -1:]  # (B, 1, N)
        steps = torch.arange(1, num_frames + 1, dtype=seed.dtype, device=seed.device)[None, :, None]  # (1, T, 1)
        if self.rep == "xyz":
            return last + steps * (last - seed[:, -2:-1])
        joints = (*seed.shape[:1], 1, self.num_joints, self.joint_size)
        previous = convert(seed[:, -2:-1].reshape(joints), self.rep, "rotmat").unflatten(-1, (3, 3))  # (B, 1, K, 3, 3)
        current = convert(last.reshape(joints), self.rep, "rotmat").unflatten(-1, (3, 3))
        delta = convert((previous.transpose(-1, -2) @ current).flatten(-2), "rotmat", "expmap")  # (B, 1, K, 3)
        powers = convert(delta * steps[..., None], "expmap", "rotmat").unflatten(-1, (3, 3))  # (B, T, K, 3, 3)
        future = convert((current @ powers).flatten(-2), "rotmat", self.rep)  # (B, T, K, D)
        return future.flatten(-2)
