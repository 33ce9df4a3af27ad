"""The validation score early stopping watches: the protocol's own windows of the validation split,
scored by the same code as the test (``posecast.evaluation``), reduced by the protocol's criterion
(``resolve.criterion_of(protocol)``, one of its metric family's):

- ``joint_angle_sum`` (AMASS): the sum over the first ``frames`` target frames of the mean
  joint-angle error, one centred window per validation sequence (docs/protocols/rotation.md#amass-spl).
- ``euler_mean`` (H3.6M, CMU): the mean over windows and target frames of the per-window Euler error.
- ``mpjpe_mean`` (3D protocols): the mean MPJPE (mm, all joints) over windows and target frames.

The windows are cut once; each call only predicts and scores. Lower is better.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping

import torch

from posecast.evaluation.protocols import get_protocol
from posecast.evaluation.resolve import criterion_of, family_of
from posecast.evaluation.runner import predict_samples, score_samples
from posecast.evaluation.samples import protocol_samples
from posecast.forecaster import Forecaster

__all__ = ["make_validator", "Validator", "criterion_label"]


class Validator:
    """``validator(forecaster) -> float``: the score of a forecaster on fixed validation windows
    (NaN if it diverged); ``metric``: what the score is, for progress lines (``joint angle sum over 24
    frames (rad)``).
    """

    def __init__(self, samples, *, criterion: Callable[[Mapping], float], metric: str = "validation score"):
        self.samples, self.criterion, self.metric = samples, criterion, metric

    def __call__(self, forecaster: Forecaster) -> float:
        pred = predict_samples(forecaster, self.samples)
        if not torch.isfinite(pred).all():
            return float("nan")
        return self.criterion(score_samples(pred, self.samples)["per_frame"])


def make_validator(store, *, protocol: str, frames: int | None = None) -> Validator:
    """The validator of ``protocol`` on the store's validation split;
    ``frames``: target frames (default: the protocol's).
    """
    proto = get_protocol(protocol)
    samples = protocol_samples(store, proto, split="validation", target_frames=frames)
    return Validator(samples, criterion=criterion_of(proto), metric=criterion_label(proto, samples.target.shape[1]))


def criterion_label(protocol, frames: int) -> str:
    """What the protocol's validation criterion measures over ``frames`` target frames, in its family's unit:
    ``mpjpe mean over 25 frames (mm)``."""
    proto = get_protocol(protocol)
    return f"{proto.validation.replace('_', ' ')} over {frames} frames ({family_of(proto).unit})"
