"""K futures a window of each model on a stochastic protocol's windows, as the viewer draws them: the observation,
the true future, every model's K futures and the best of them by ADE (docs/protocols/stochastic.md).

Positions are of every joint of the skeleton in metres, the root at the origin (the benchmark subtracts it; it is
drawn at 0), so a window draws as a skeleton. The futures come from the same batches and noise as ``posecast
evaluate`` draws them (``stochastic_scoring.sampled_futures``): for all windows, the same ``seed`` and K give
``evaluate``'s futures, and ``best`` is its per-window ``best_sample``.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
import torch

from posecast.errors import InputError
from posecast.evaluation.family_stochastic import drawn_positions
from posecast.evaluation.resolve import family_of
from posecast.evaluation.samples import ProtocolSamples
from posecast.evaluation.stochastic_scoring import sampled_futures, scored_windows, settings_of
from posecast.forecaster import Forecaster
from posecast.metrics.stochastic import best_samples
from posecast.skeleton import Skeleton

__all__ = ["WindowFutures", "window_futures", "drawn_futures"]


@dataclass(frozen=True)
class WindowFutures:
    """The futures of some windows of a stochastic protocol, n windows, K futures a model.

    windows (n,): their indices in the protocol's window order; subjects, sequences, actions (n,), starts (n,);
    observation (n, Ts, J, 3), truth (n, T, J, 3): positions in metres of every joint, the root at the origin;
    futures ``{label: (n, K, T, J, 3)}`` (K = 1 for a deterministic model); best ``{label: (n,)}``: the index of
    each window's best future by ADE (the first of equal ones); ade ``{label: (n,)}``: that future's ADE (m, the
    whole pose vector's norm, as the benchmark's ADE); seed: the noise's seed.
    """

    protocol: str
    skeleton: Skeleton
    fps: float
    windows: np.ndarray
    subjects: np.ndarray
    sequences: np.ndarray
    starts: np.ndarray
    actions: np.ndarray
    observation: np.ndarray
    truth: np.ndarray
    futures: dict[str, np.ndarray]
    best: dict[str, np.ndarray]
    ade: dict[str, np.ndarray]
    seed: int


def _pick(samples: ProtocolSamples, windows) -> tuple[ProtocolSamples, np.ndarray]:
    count = len(samples.seed)
    if windows is None:
        return samples, np.arange(count)
    pick = np.asarray(windows, dtype=np.int64).reshape(-1)
    if pick.size and (pick.min() < 0 or pick.max() >= count):
        raise InputError(f"window indices must lie in 0..{count - 1}, got {pick.min()}…{pick.max()}")
    fields = ("seed", "target", "actions", "sequences", "starts", "subjects")
    picked = {f: getattr(samples, f)[pick] for f in fields if getattr(samples, f) is not None}
    return dataclasses.replace(samples, **picked), pick


def window_futures(
    forecasters: Mapping[str, Forecaster],
    samples: ProtocolSamples,
    *,
    windows=None,
    num_samples: int | None = None,
    seed: int = 0,
) -> WindowFutures:
    """Each forecaster's K futures of the windows ``windows`` (indices of ``samples``' windows; None: all) of a
    stochastic protocol's ``samples`` (``protocol_samples(store, "humaneva-dlow")``), K = ``num_samples`` (default:
    the protocol's), the noise seeded with ``seed`` (a generator a model, each from the same seed)."""
    if not family_of(samples.protocol).sampled:
        raise InputError(
            f"protocol {samples.protocol.name} predicts one future a window; K futures need a stochastic one"
        )
    sub, pick = _pick(samples, windows)
    skeleton = sub.scoring_skeleton()
    scored = scored_windows(sub)
    k = settings_of(samples.protocol).samples if num_samples is None else int(num_samples)
    futures, best, ade = {}, {}, {}
    for label, forecaster in forecasters.items():
        if not skeleton.same_joints(forecaster.skeleton):
            raise InputError(
                f"{label}: the model's skeleton {forecaster.skeleton.name!r} is not the data's {skeleton.name!r}"
            )
        generator = torch.Generator().manual_seed(int(seed))
        parts = [
            pred
            for _, pred in sampled_futures(
                forecaster, sub.seed, num_frames=sub.target.shape[1], num_samples=k, generator=generator
            )
        ]
        pred = torch.cat(parts) if parts else scored.target.new_zeros(0, 1, *scored.target.shape[1:])
        futures[label], best[label], ade[label] = drawn_futures(pred, scored.target, skeleton)
    return WindowFutures(
        protocol=samples.protocol.name,
        skeleton=skeleton,
        fps=samples.protocol.fps,
        windows=pick,
        subjects=scored.subjects,
        sequences=scored.sequences,
        starts=scored.starts,
        actions=scored.actions,
        observation=drawn_positions(scored.seed, skeleton),
        truth=drawn_positions(scored.target, skeleton),
        futures=futures,
        best=best,
        ade=ade,
        seed=int(seed),
    )


def drawn_futures(pred, target, skeleton: Skeleton) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Flat root-relative futures ``pred`` (n, K, T, P·3) of windows whose truth is ``target`` (n, T, P·3) →
    their positions (n, K, T, J, 3) as drawn, each window's best future by ADE (n,) and that future's ADE (n,),
    as ``evaluate`` picks and scores it (:func:`~posecast.metrics.stochastic.best_samples`)."""
    index, frames = best_samples(pred, target)  # (n,), (n, T)
    return drawn_positions(pred, skeleton), index.numpy(), frames.mean(-1).numpy()
