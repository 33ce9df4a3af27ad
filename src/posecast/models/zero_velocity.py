"""Zero-velocity baseline: every predicted frame repeats the last seed frame (Martinez et al. 2017)."""

from __future__ import annotations

import torch

from posecast.models.base import ModelOutput, MotionModel
from posecast.models.heads import HeadSpec
from posecast.models.registry import register_model
from posecast.skeleton import Skeleton

__all__ = ["ZeroVelocity"]


@register_model("zero_velocity", baseline=True)
class ZeroVelocity(MotionModel):
    """No parameters; ``forward`` returns the same output shapes as the others so a loss can be computed."""

    def __init__(self, options: None = None, *, head: HeadSpec | None = None, skeleton: Skeleton, rep: str):
        super().__init__(skeleton=skeleton, rep=rep)

    def forward(self, seed: torch.Tensor, target: torch.Tensor) -> ModelOutput:
        self._check(seed, target)
        return ModelOutput(self.predict(seed, target.shape[1]), target, seed.new_zeros(()))

    def predict(self, seed: torch.Tensor, num_frames: int) -> torch.Tensor:
        self._check(seed)
        last = seed[:, -1:]  # (B, 1, N)
        return last.expand(-1, num_frames, -1).clone()  # (B, T, N)
