"""Run a predictor over a protocol's windows and score it."""

from __future__ import annotations

from typing import Callable

import numpy as np
import torch

from posecast.evaluation.samples import ProtocolSamples
from posecast.evaluation.scoring import score_rotations
from posecast.rotations import expmap_to_rotmat

__all__ = ["evaluate_samples", "zero_velocity_predictor", "Predictor"]

#: ``predict(seed_expmap (N, Ts, J, 3), num_frames) -> local rotation matrices (N, T, K or J, 3, 3)``
Predictor = Callable[[torch.Tensor, int], torch.Tensor]


def zero_velocity_predictor(seed: torch.Tensor, num_frames: int) -> torch.Tensor:
    """Repeat the last seed frame (SPEC §6), every joint."""
    last = expmap_to_rotmat(seed[:, -1:])  # (N, 1, J, 3, 3)
    return last.expand(-1, num_frames, -1, -1, -1)


def evaluate_samples(predict: Predictor, samples: ProtocolSamples, *, batch_size: int = 256) -> dict:
    """Predict every window (in batches of ``batch_size``) and score with the samples' protocol."""
    skeleton = samples.scoring_skeleton()
    seed = torch.from_numpy(np.ascontiguousarray(samples.seed, dtype=np.float32))
    num_frames = samples.target.shape[1]
    with torch.no_grad():
        pred = torch.cat([predict(seed[i : i + batch_size], num_frames).to(torch.float64) for i in range(0, len(seed), batch_size)])
    target = expmap_to_rotmat(torch.from_numpy(samples.target).to(torch.float64))
    if pred.shape[-3] != target.shape[-3]:
        target = target[..., list(skeleton.major_joints), :, :]
    result = score_rotations(pred, target, protocol=samples.protocol, skeleton=skeleton, actions=samples.actions)
    if samples.skipped:
        result["skipped_actions"] = list(samples.skipped)
    return result
