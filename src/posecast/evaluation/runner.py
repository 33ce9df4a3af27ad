"""The one evaluation path: a forecaster predicts a protocol's windows, the protocol's metric family scores them.

Test (``posecast evaluate``, the end of ``posecast train``), validation during training and the
parameter-free baselines all run :func:`evaluate_samples`. A family that predicts and scores in one streamed pass
(``MetricFamily.evaluate``: the stochastic protocols' K futures a window) runs it; the others predict every window,
then score.
"""

from __future__ import annotations

import torch

from posecast.data.features import feature_size
from posecast.data.normalization import Normalizer
from posecast.errors import InputError
from posecast.evaluation.protocols import get_protocol
from posecast.evaluation.resolve import family_of
from posecast.evaluation.samples import ProtocolSamples, protocol_samples
from posecast.evaluation.scoring import unknown_options
from posecast.forecaster import Forecaster
from posecast.models import baseline_model, build_model, model_config
from posecast.skeleton import Skeleton

__all__ = [
    "evaluate_samples",
    "evaluate_forecaster",
    "predict_samples",
    "score_samples",
    "baseline_forecaster",
]


def baseline_forecaster(name: str, *, skeleton: Skeleton, protocol) -> Forecaster:
    """A parameter-free baseline as a forecaster in the representation of the protocol's metric family."""
    backbone = baseline_model(name)  # a registered ``baseline=True`` model (posecast.models.list_baselines)
    rep = family_of(protocol).representation
    config = model_config(backbone=backbone)
    model = build_model(config, skeleton=skeleton, rep=rep)
    # The baselines extrapolate real rotations or positions: no normalization.
    return Forecaster(
        model,
        model_config=config,
        skeleton=skeleton,
        rep=rep,
        normalizer=Normalizer.identity(feature_size(skeleton, rep)),
        meta={"baseline": name},
    )


def _check_joints(forecaster: Forecaster, samples: ProtocolSamples) -> None:
    if not samples.scoring_skeleton().same_joints(forecaster.skeleton):
        raise InputError(
            f"the data's skeleton {samples.scoring_skeleton().name!r} has other joints than the model's "
            f"{forecaster.skeleton.name!r}"
        )


def predict_samples(forecaster: Forecaster, samples: ProtocolSamples) -> torch.Tensor:
    """The forecaster's predictions of every window, as the protocol's metric family predicts them: local
    rotations (N, T, K, 3, 3), positions in mm (N, T, P, 3) for the MPJPE protocols, or K futures of
    root-relative positions in metres (N, K, T, P, 3) for the stochastic ones."""
    _check_joints(forecaster, samples)
    return family_of(samples.protocol).predict(forecaster, samples)


def evaluate_samples(forecaster: Forecaster, samples: ProtocolSamples, /, **options) -> dict:
    """Predict every window of ``samples`` and score it with the samples' protocol; ``options``: the family's
    (``MetricFamily.options``: the stochastic protocols' ``samples``, ``seed``, FID's), None values left out."""
    family = family_of(samples.protocol)
    options = {name: value for name, value in options.items() if value is not None}
    unknown = [name for name in options if name not in family.options]
    if unknown:
        raise unknown_options(samples.protocol, {name: options[name] for name in unknown})
    if family.evaluate is None:
        return score_samples(predict_samples(forecaster, samples), samples)
    _check_joints(forecaster, samples)
    result = family.evaluate(forecaster, samples, **options)
    if samples.skipped:
        result["skipped_actions"] = list(samples.skipped)
    return result


def score_samples(pred: torch.Tensor, samples: ProtocolSamples) -> dict:
    """Score predictions of every window (:func:`predict_samples`' output) with the samples' protocol."""
    result = family_of(samples.protocol).score_windows(pred, samples)
    if samples.skipped:
        result["skipped_actions"] = list(samples.skipped)
    return result


def evaluate_forecaster(
    forecaster: Forecaster, data, protocol, *, split: str = "test", target_frames: int | None = None, **options
) -> dict:
    """Score ``forecaster`` on the windows of ``protocol`` from ``data``
    (a store, its folder, a raw H3.6M or CMU folder); ``options``: the family's (:func:`evaluate_samples`).
    """
    proto = get_protocol(protocol)
    samples = protocol_samples(data, proto, split=split, target_frames=target_frames)  # checks the data's skeleton
    if not proto.accepts_skeleton(forecaster.skeleton.name):
        raise InputError(
            f"the model's skeleton {forecaster.skeleton.name!r} does not match protocol {proto.name} ({proto.skeleton})"
        )
    return evaluate_samples(forecaster, samples, **options)
