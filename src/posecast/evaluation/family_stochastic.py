"""The ``stochastic`` metric family (docs/protocols/stochastic.md): K futures a window of joint positions, scored
by diversity (APD), best-of-K accuracy (ADE, FDE), multimodal accuracy (MMADE, MMFDE), their per-joint means, CMD
and FID, under both averaging rules. The registry imports this module on its first read.

Poses are the benchmark's: the root subtracted from every joint and dropped, joint-major, metres
(``data.features.positions_to_features``). ``evaluate`` streams the windows through the model (one
``Forecaster.sample_positions`` pass a batch, all K at once) into a :class:`~posecast.evaluation.stochastic_scoring.
StochasticRun`, so no more than a batch of futures is ever in memory; ``predict`` + ``score_windows`` (validation,
the viewer) give the same numbers from futures held whole.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import torch

from posecast.data.features import positions_to_features
from posecast.errors import InputError, all_finite
from posecast.evaluation.families import FamilyView, MetricFamily, Table, register_family
from posecast.evaluation.samples import ProtocolSamples
from posecast.evaluation.scoring import check_metres
from posecast.evaluation.stochastic_scoring import (
    FIDOptions,
    StochasticRun,
    batch_windows,
    sampled_futures,
    scored_windows,
    settings_of,
    windows_of,
)
from posecast.evaluation.stochastic_tables import (
    STOCHASTIC_LEGEND,
    stochastic_caption,
    stochastic_comparison,
    stochastic_rows,
    stochastic_title,
)
from posecast.metrics.entries import Metric, metric_registry
from posecast.metrics.stochastic import best_samples
from posecast.skeleton import Skeleton

if TYPE_CHECKING:  # the score path loads no model code
    from posecast.forecaster import Forecaster

__all__ = ["STOCHASTIC", "STOCHASTIC_METRICS", "SampledPredictions", "drawn_positions"]

_WHOLE_POSE = (
    "in metres, the L2 norm of a frame's **whole** flattened pose vector, not a per-joint mean: about √14 ≈ 3.7× a "
    "per-joint error on HumanEva-I, √16 = 4× on Human3.6M"
)

# protocol: docs/protocols/stochastic.md#metrics — the published metrics (whole-pose norms), the per-joint means
# under other names, and BeLFusion's distribution metrics.
#: the stochastic family's metrics
STOCHASTIC_METRICS = metric_registry(
    "stochastic metric",
    Metric(
        "apd",
        "APD",
        "m",
        4,
        "mean",
        legend='average pairwise distance of the K futures ("Diversity" in DLow, GSPS, STARS): the mean over pairs of '
        f"the norm of their difference flattened over all frames, {_WHOLE_POSE[: _WHOLE_POSE.index(',')]} (not divided "
        "by frames or joints); 0 for one future; higher is more diverse.",
    ),
    Metric(
        "ade",
        "ADE",
        "m",
        4,
        "mean",
        legend=f"the best of K futures' mean error over the predicted frames, {_WHOLE_POSE}.",
        curve="best-of-K error (m, whole pose)",
    ),
    Metric("fde", "FDE", "m", 4, "mean", legend=f"the best of K futures' error at the last frame, {_WHOLE_POSE}."),
    Metric(
        "mmade",
        "MMADE",
        "m",
        4,
        "mean",
        legend="ADE against each future of the window's multimodal set (the windows whose last observed pose lies "
        f"within the threshold), the best future for each, averaged over the set; {_WHOLE_POSE}.",
    ),
    Metric("mmfde", "MMFDE", "m", 4, "mean", legend=f"FDE as MMADE takes ADE; {_WHOLE_POSE}."),
    Metric(
        "ade_joint",
        "ADE/joint",
        "m",
        4,
        "mean",
        tabled=False,
        legend="posecast's per-joint ADE: the best future's mean over frames and joints of each joint's distance (m).",
    ),
    Metric(
        "fde_joint",
        "FDE/joint",
        "m",
        4,
        "mean",
        tabled=False,
        legend="posecast's per-joint FDE: the best future's mean over joints of each joint's distance at the last "
        "frame (m).",
    ),
    Metric(
        "cmd",
        "CMD",
        "m",
        3,
        "mean",
        legend="BeLFusion's cumulative motion distribution distance: each class's mean per-joint motion per frame "
        "against the class's constant, weighted to the early frames (Human3.6M: BeLFusion's constants; HumanEva-I: "
        "posecast's own, from the training windows).",
    ),
    Metric(
        "fid",
        "FID",
        "",
        3,
        "mean",
        legend="the Fréchet distance of an action classifier's features of the true and the predicted futures "
        "(BeLFusion's classifier, supplied with --fid-classifier; its random initial state seeded and stated).",
    ),
)


class SampledPredictions:
    """K futures a window as a predictions file holds them, read a chunk of windows at a time:
    ``array`` (N, K, T, P or J, 3) metres (a memory-mapped file member stays on disk)."""

    def __init__(self, array, skeleton: Skeleton, name: str):
        self.array, self.skeleton, self.name = array, skeleton, name

    @property
    def shape(self) -> tuple[int, ...]:
        return tuple(self.array.shape)

    def chunks(self):
        """``(window ids, (n, K, T, P·3) float tensor)``: flat root-relative metres, the root subtracted where given;
        the chunks of ``evaluate``'s batches (:func:`~posecast.evaluation.stochastic_scoring.batch_windows`)."""
        size = batch_windows(self.shape[1])
        for begin in range(0, self.shape[0], size):
            part = torch.as_tensor(np.ascontiguousarray(self.array[begin : begin + size]))
            if not all_finite(part):
                raise InputError(
                    f"{self.name} holds NaN or Inf values (windows {begin}…{min(begin + size, self.shape[0]) - 1})"
                )
            yield np.arange(begin, begin + part.shape[0]), _flat(part, self.skeleton)

    def windows(self, indices) -> torch.Tensor:
        """The futures of the windows ``indices`` as :meth:`chunks` gives them: (n, K, T, P·3) flat root-relative
        metres (only those windows read from a memory-mapped member)."""
        part = torch.as_tensor(np.ascontiguousarray(self.array[np.asarray(indices, dtype=np.int64)]))
        if not all_finite(part):
            raise InputError(f"{self.name} holds NaN or Inf values")
        return _flat(part, self.skeleton)


def _flat(x: torch.Tensor, skeleton: Skeleton) -> torch.Tensor:
    """(…, T, P or J, 3) → (…, T, P·3): the scored joints as given, or every joint with the root subtracted."""
    if x.shape[-2] == skeleton.num_joints:
        return positions_to_features(x, skeleton)
    return x.flatten(-2)


def _parse(x, *, skeleton: Skeleton, rep: str | None, name: str):
    """``score``'s arrays: ``pred`` (N, K, T, P or J, 3) → :class:`SampledPredictions`; any other (``target``,
    ``seed``) (N, T, P or J, 3) → (N, T, P·3) tensor. P: the scored joints, root-relative; J: every joint with the
    root (subtracted here). Metres, judged by the bones."""
    counts = (len(skeleton.position_joints), skeleton.num_joints)
    sampled = name == "pred"
    array = x if isinstance(x, (np.ndarray, torch.Tensor)) else np.asarray(x)
    layout = "(windows, K, frames, joints, 3)" if sampled else "(windows, frames, joints, 3)"
    if array.ndim != (5 if sampled else 4) or array.shape[-1] != 3 or array.shape[-2] not in counts:
        raise InputError(
            f"{name} must have shape {layout} in metres, the joints {counts[0]} (the scored ones, root-relative) "
            f"or {counts[1]} (every {skeleton.name} joint with the root)"
            + (", a K axis even for one future" if sampled else "")
            + f"; got {tuple(array.shape)}"
        )
    floating = array.dtype.kind == "f" if isinstance(array, np.ndarray) else array.is_floating_point()
    if not floating:
        raise InputError(f"{name} holds {array.dtype} values, expected floating-point numbers")
    if sampled:
        if array.shape[1] < 1:
            raise InputError(f"{name} holds no future a window (K = 0)")
        head = torch.as_tensor(np.ascontiguousarray(array[:8]))
        if all_finite(head) and head.numel():
            check_metres(head.flatten(0, 1), skeleton=skeleton, name=name)  # NaN is named as the chunks are read
        return SampledPredictions(array, skeleton, name)
    tensor = torch.as_tensor(np.asarray(array)) if isinstance(array, np.ndarray) else array
    if not all_finite(tensor):
        raise InputError(f"{name} holds NaN or Inf values")
    if tensor.numel():
        check_metres(tensor, skeleton=skeleton, name=name)
    return _flat(tensor, skeleton)


def _fid(fid_classifier=None, fid_state=None, fid_draws=None) -> FIDOptions | None:
    if fid_classifier is None:
        if fid_state is not None or fid_draws is not None:
            raise InputError("--fid-state and --fid-draws go with --fid-classifier FILE (BeLFusion's classifier)")
        return None
    return FIDOptions(Path(fid_classifier), fid_state or "random", 3 if fid_draws is None else int(fid_draws))


def _score(
    pred: SampledPredictions,
    target: torch.Tensor,
    *,
    protocol,
    skeleton: Skeleton,
    actions=None,
    seed=None,
    subjects=None,
    sequences=None,
    starts=None,
    **options,
) -> dict:
    n, k, t = pred.shape[:3]
    if seed is None:
        raise InputError(
            "no 'seed': the multimodal sets are built from the windows' observations; keep 'seed' as `posecast "
            "windows` wrote it, or give --data STORE"
        )
    if n != target.shape[0] or t != target.shape[1]:
        raise InputError(
            f"pred {pred.shape} does not hold K futures of the {target.shape[0]} windows × {target.shape[1]} frames "
            "of 'target': the layout is (windows, K, frames, joints, 3)"
        )
    if seed.shape[0] != n:
        raise InputError(f"seed holds {seed.shape[0]} windows, target {n}")
    windows = windows_of(
        protocol, skeleton, seed, target, subjects=subjects, sequences=sequences, starts=starts, actions=actions
    )
    run = StochasticRun(windows, fid=_fid(**options))
    for ids, chunk in pred.chunks():
        run.add(ids, chunk)
    return run.result()


def _num_samples(samples: ProtocolSamples, given: int | None, forecaster: Forecaster) -> int:
    settings = settings_of(samples.protocol)
    if given is not None:
        return int(given)
    if samples.split != "validation":
        return settings.samples
    # protocol: docs/protocols/stochastic.md#validation — validation draws fewer futures (best-of-K ADE, cheaper),
    # at most what the model can draw (a DLow mapping trained for fewer than the validation's K)
    most = forecaster.model.max_samples
    return settings.validation_samples if most is None else min(settings.validation_samples, most)


def _evaluate(
    forecaster: Forecaster,
    protocol_samples: ProtocolSamples,
    *,
    samples: int | None = None,
    seed: int | None = None,
    fid_classifier=None,
    fid_state: str | None = None,
    fid_draws: int | None = None,
) -> dict:
    """Predict K futures of every window batch by batch (one ``sample`` pass each) and score them as they come."""
    if samples is not None and samples < 1:
        raise InputError(f"--samples must be at least 1, got {samples}")
    seed = 0 if seed is None else int(seed)
    run = StochasticRun(scored_windows(protocol_samples), fid=_fid(fid_classifier, fid_state, fid_draws))
    generator = torch.Generator().manual_seed(seed)
    futures = sampled_futures(
        forecaster,
        protocol_samples.seed,
        num_frames=protocol_samples.target.shape[1],
        num_samples=_num_samples(protocol_samples, samples, forecaster),
        generator=generator,
    )
    for ids, pred in futures:
        run.add(ids, pred)
    return run.result(sampling_seed=seed)


def _predict(forecaster: Forecaster, samples: ProtocolSamples) -> torch.Tensor:
    """All windows' futures (N, K, T, P, 3) root-relative metres, noise seeded with 0 (as ``evaluate`` draws them)."""
    generator = torch.Generator().manual_seed(0)
    k = _num_samples(samples, None, forecaster)
    parts = [
        pred
        for _, pred in sampled_futures(
            forecaster, samples.seed, num_frames=samples.target.shape[1], num_samples=k, generator=generator
        )
    ]
    return torch.cat(parts).unflatten(-1, (-1, 3))


def _score_windows(pred: torch.Tensor, samples: ProtocolSamples) -> dict:
    run = StochasticRun(scored_windows(samples))
    flat = torch.as_tensor(pred).flatten(-2)  # (N, K, T, P·3)
    size = batch_windows(flat.shape[1])
    for begin in range(0, flat.shape[0], size):
        run.add(np.arange(begin, min(begin + size, flat.shape[0])), flat[begin : begin + size])
    return run.result(sampling_seed=0)


def drawn_positions(features, skeleton: Skeleton) -> np.ndarray:
    """Flat root-relative features (…, T, P·3) → (…, T, J, 3) positions of every joint, the root at the origin
    (what the viewer draws)."""
    features = torch.as_tensor(features)
    out = features.new_zeros(*features.shape[:-1], skeleton.num_joints, 3)
    out[..., list(skeleton.position_joints), :] = features.unflatten(-1, (-1, 3))
    return out.numpy()


def _truth(positions: np.ndarray, skeleton: Skeleton) -> np.ndarray:
    return drawn_positions(positions_to_features(torch.from_numpy(np.asarray(positions)), skeleton), skeleton)


def _best_view(pred: torch.Tensor, truth: np.ndarray, skeleton: Skeleton) -> np.ndarray:
    """Each window's best future by ADE, drawn (the viewer of one future a model)."""
    joints = list(skeleton.position_joints)
    target = torch.from_numpy(np.ascontiguousarray(truth[..., joints, :])).flatten(-2)
    flat = torch.as_tensor(pred).flatten(-2)  # (N, K, T, P·3)
    best, _ = best_samples(flat, target)
    return drawn_positions(flat[torch.arange(flat.shape[0]), best], skeleton)


def _window_arrays(samples: ProtocolSamples) -> dict:
    """The windows file's arrays besides seed, target and names: subjects, the multimodal sets (CSR), K."""
    windows = scored_windows(samples)
    settings = settings_of(samples.protocol)
    arrays = {
        "subjects": windows.subjects,
        "multimodal_indices": windows.sets.indices.numpy(),
        "multimodal_offsets": windows.sets.offsets.numpy(),
        "multimodal_threshold": np.float64(windows.sets.threshold),
        "samples": np.int64(settings.samples),
    }
    if bool((windows.subjects != "").all()):
        from posecast.data.windows import window_list_sha256

        arrays["windows_sha256"] = np.str_(window_list_sha256(windows.subjects, windows.sequences, windows.starts))
    return arrays


def _scored_positions(positions: np.ndarray, skeleton: Skeleton) -> np.ndarray:
    """Positions (N, T, J, 3) in metres → (N, T, P, 3) float32 root-relative (``posecast windows``' seed, target)."""
    flat = positions_to_features(torch.from_numpy(np.asarray(positions)), skeleton)
    return flat.unflatten(-1, (-1, 3)).numpy().astype(np.float32)


# protocol: docs/protocols/stochastic.md — K futures a window, scored in metres under both averaging rules.
STOCHASTIC = register_family(
    MetricFamily(
        name="stochastic",
        description="K futures a window of joint positions in metres: APD, ADE, FDE, MMADE, MMFDE (whole-pose "
        "norms), per-joint ADE/FDE, CMD, FID, under both averaging rules (docs/protocols/stochastic.md)",
        representation="xyz",
        unit="m",
        metrics=STOCHASTIC_METRICS,
        predict=_predict,
        score_windows=_score_windows,
        parse=_parse,
        score=_score,
        tables={
            "stochastic": Table(
                rows=stochastic_rows,
                title=stochastic_title,
                compare=stochastic_comparison,
                report_layouts=("stochastic",),
                legend=STOCHASTIC_LEGEND,
                caption=stochastic_caption,
                heading="model × averaging rule",
            )
        },
        # protocol: docs/protocols/stochastic.md#validation — best-of-K ADE of the validation windows: the mean over
        # frames of the per-frame error of each window's best future, mean over windows, is that ADE
        criteria={"best_of_k_ade": lambda per_frame: float(np.mean(per_frame["ade"]))},
        result_keys=("rules", "windows"),
        windows=_scored_positions,
        window_arrays=_window_arrays,
        evaluate=_evaluate,
        options=("samples", "seed", "fid_classifier", "fid_state", "fid_draws"),
        sampled=True,
        view=FamilyView(
            truth=_truth,
            prediction=_best_view,
            units="m",
            metric="the best of K futures by ADE: the L2 norm of a frame's whole pose vector (m), root-relative",
            error_joints=lambda skeleton: tuple(skeleton.position_joints),
        ),
    )
)
