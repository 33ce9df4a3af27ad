"""The validation score early stopping watches: the protocol's own windows of the validation split,
scored by the same code as the test (``posecast.evaluation``), reduced by the protocol's criterion
(``resolve.criterion_of(protocol)``, one of its metric family's):

- ``joint_angle_sum`` (AMASS): the sum over the first ``frames`` target frames of the mean
  joint-angle error, one centred window per validation sequence (docs/protocols/rotation.md#amass-spl).
- ``euler_mean`` (H3.6M, CMU): the mean over windows and target frames of the per-window Euler error.
- ``mpjpe_mean`` (3D protocols): the mean MPJPE (mm, all joints) over windows and target frames.

A protocol's family decides how its windows are predicted and scored (``MetricFamily.predict``,
``score_windows``, ``criteria``): a stochastic family plugs in there, with a criterion of its own. A run
without a protocol (``eval.protocol: none``) validates a positions model with :class:`SampleValidator`
instead: the best-of-K ADE of the stochastic benchmark on fixed windows of the store's validation split.

The windows are cut once; each call only predicts and scores. Lower is better.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence

import numpy as np
import torch

from posecast.data.features import pose_features
from posecast.data.store import MotionStore, SequenceRecord
from posecast.data.windows import dlow_windows
from posecast.errors import InputError
from posecast.evaluation.protocols import get_protocol
from posecast.evaluation.resolve import criterion_of, family_of
from posecast.evaluation.runner import predict_samples, score_samples
from posecast.evaluation.samples import protocol_samples
from posecast.forecaster import Forecaster
from posecast.metrics.multimodal import MultimodalSets
from posecast.metrics.stochastic import window_metrics

__all__ = ["make_validator", "Validator", "criterion_label", "SampleValidator", "make_sample_validator"]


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


class SampleValidator:
    """``validator(forecaster) -> float``: the mean over fixed windows of the best-of-K ADE in metres,
    min_k (1/T) Σ_t ‖ŷ_{k,t} − y_t‖, the norm of a frame's whole pose vector (the stochastic benchmark's
    ADE, docs/protocols/stochastic.md#metrics, computed by ``metrics.stochastic.window_metrics``), K =
    ``samples`` futures a window from the model's ``sample`` (a deterministic model gives one: its mean
    frame error).

    ``seed`` (N, Ts, D), ``target`` (N, T, D): the windows as ``xyz`` features in metres. The noise comes from
    a generator seeded with ``noise_seed`` anew at every call, so two validations of the same weights give the
    same score and the run's own random streams are not touched. Windows go through the model ``batch`` at a
    time (B·K rows a pass).
    """

    def __init__(self, seed: torch.Tensor, target: torch.Tensor, *, samples: int, noise_seed: int = 0, batch: int = 64):
        self.seed, self.target, self.samples = seed, target, samples
        self.noise_seed, self.batch = noise_seed, batch
        self.metric = f"best-of-{samples} ADE over {target.shape[1]} frames (m)"
        n = len(target)
        self._sets = MultimodalSets(torch.arange(n), torch.arange(n + 1), threshold=0.0)  # singletons: M_i = {i}

    @torch.no_grad()
    def __call__(self, forecaster) -> float:
        model, normalizer, device = forecaster.model, forecaster.normalizer, forecaster.device
        generator = torch.Generator(device="cpu").manual_seed(self.noise_seed)
        frames, errors = self.target.shape[1], []
        for begin in range(0, len(self.seed), self.batch):
            seed = normalizer.normalize(self.seed[begin : begin + self.batch]).float().to(device)  # (B, Ts, N)
            futures = normalizer.denormalize(model.sample(seed, frames, self.samples, generator=generator))
            futures = futures.to(self.target)  # (B, K, T, D)
            if not bool(torch.isfinite(futures).all()):
                return float("nan")
            ids = torch.arange(begin, begin + len(futures))
            # the benchmark's own ADE (metrics.stochastic); each window its own set, so nothing multimodal is paid
            errors.append(window_metrics(futures, ids, targets=self.target, sets=self._sets, joint=False)["ade"])
        return float(torch.cat(errors).mean())


def make_sample_validator(
    store: MotionStore,
    *,
    records: Sequence[SequenceRecord],
    seed_frames: int,
    target_frames: int,
    samples: int,
    windows: int = 0,
) -> SampleValidator:
    """A :class:`SampleValidator` on ``records`` (the validation split): the windows of DLow's rule (starts
    0, ``seed_frames``, 2·``seed_frames``, … before the sequence's end, :func:`~posecast.data.windows.dlow_windows`),
    ``windows`` of them spread evenly over the split's order (0 = all), as ``xyz`` features."""
    if not records:
        raise InputError(f"{store.path}: the store has no validation sequences (eval.protocol=none validates on them)")
    seq, starts = dlow_windows([r.length for r in records], history=seed_frames, future=target_frames)
    if len(seq) == 0:
        raise InputError(
            f"{store.path}: no validation sequence is longer than the {seed_frames + target_frames} frames of a window"
        )
    if 0 < windows < len(seq):
        keep = np.unique(np.linspace(0, len(seq) - 1, windows).round().astype(np.int64))
        seq, starts = seq[keep], starts[keep]
    ids = np.array([r.id for r in records], dtype=np.int64)[seq]
    poses = torch.from_numpy(store.gather(ids, starts, seed_frames + target_frames))  # (N, T, J, 3)
    x = pose_features(poses, store.skeleton_object(), "xyz", values=store.pose_values).float()  # (N, T, D)
    return SampleValidator(x[:, :seed_frames].contiguous(), x[:, seed_frames:].contiguous(), samples=samples)
