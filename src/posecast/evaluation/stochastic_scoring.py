"""K futures a window scored as the diverse-futures benchmark scores them (docs/protocols/stochastic.md).

A protocol's windows become :class:`ScoredWindows` (:func:`scored_windows`): the observations and true futures as
flat root-relative pose vectors in metres (``data.features.positions_to_features``, the one home of that
transform), their multimodal sets and their names. A :class:`StochasticRun` takes the predictions of any chunk of
windows (n, K, T, D) and keeps only per-window values (the kernel ``metrics.stochastic.StochasticScorer``, CMD's
motion curves, FID's feature moments), so a run over Human3.6M's 5,168 × 50 futures holds one chunk at a time;
:meth:`StochasticRun.result` gives the result dict of both averaging rules (``posecast score --json``).
:func:`sampled_futures` draws a forecaster's futures batch by batch; the family's ``evaluate`` feeds them to a run.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch

from posecast.data.features import positions_to_features
from posecast.data.windows import window_list_sha256
from posecast.errors import InputError, all_finite, check_choice, warn
from posecast.evaluation.protocols import Protocol, StochasticSettings
from posecast.evaluation.resolve import family_of
from posecast.evaluation.samples import ProtocolSamples
from posecast.metrics.cmd import (
    H36M_ACTIONS,
    H36M_CMD_CONSTANTS,
    HUMANEVA_ACTIONS,
    HUMANEVA_CMD_CONSTANTS,
    action_classes,
    cmd,
)
from posecast.metrics.fid import INITIAL_STATES, FIDScorer, load_fid_classifier
from posecast.metrics.multimodal import AVERAGING_RULES, MultimodalSets, average, multimodal_sets
from posecast.metrics.stochastic import StochasticScorer
from posecast.skeleton import Skeleton

__all__ = [
    "CMD_CONSTANTS",
    "CMDConstants",
    "FIDOptions",
    "ScoredWindows",
    "StochasticRun",
    "scored_windows",
    "settings_of",
    "sampled_futures",
    "rule_masks",
    "distance_note",
    "batch_windows",
]

#: rows B·K of one model pass (and windows · K of one scored chunk): temporaries of a few MB, which the allocator
#: reuses (STARS's 50 futures of 20 windows a pass, 1,000 rows, spend a third of their time in fresh pages)
_ROWS = 128


def batch_windows(num_samples: int) -> int:
    """Windows a batch of K futures each (about 128 rows): the model's passes and the scored chunks alike, so a
    file of futures scores bit for bit as ``evaluate`` of the same futures."""
    return max(1, _ROWS // max(1, int(num_samples)))


#: the CMD metric's own keys: not per-window values
_WHOLE_SET = ("cmd", "fid")


@dataclass(frozen=True)
class CMDConstants:
    """The classes of CMD (a window's action, its sequence name up to the first space) and their mean motions."""

    classes: tuple[str, ...]
    values: tuple[float, ...]
    label: str


# protocol: docs/protocols/stochastic.md#cmd-and-fid-human36m — BeLFusion's constants on Human3.6M; HumanEva-I
# has none published: posecast's own, from the training windows (metrics/cmd.py), labelled as such.
#: ``StochasticSettings.cmd`` → the constants
CMD_CONSTANTS = {
    "belfusion-h36m": CMDConstants(H36M_ACTIONS, H36M_CMD_CONSTANTS, "BeLFusion's Human3.6M constants"),
    "posecast-humaneva": CMDConstants(
        HUMANEVA_ACTIONS,
        HUMANEVA_CMD_CONSTANTS,
        "posecast's own constants (none are published): the mean motion of each class over the 181 training windows",
    ),
}


@dataclass(frozen=True)
class FIDOptions:
    """FID of a run: the classifier file (BeLFusion's ``h36m_classifier.pth``), its GRU's initial state
    (``random``: BeLFusion's protocol, seeds 0 … draws − 1; ``zeros``: a variant) and the draws."""

    classifier: Path
    state: str = "random"
    draws: int = 3

    def __post_init__(self):
        check_choice("--fid-state", self.state, INITIAL_STATES)
        if self.draws < 1:
            raise InputError(f"--fid-draws must be at least 1, got {self.draws}")


def settings_of(protocol: Protocol) -> StochasticSettings:
    """The protocol's :class:`StochasticSettings` (a protocol of the stochastic family without them is a bug)."""
    if protocol.stochastic is None:
        raise ValueError(f"protocol {protocol.name}: a protocol of K futures a window needs its stochastic settings")
    return protocol.stochastic


@dataclass(frozen=True)
class ScoredWindows:
    """A protocol's windows as the benchmark scores them.

    seed (N, Ts, D), target (N, T, D): flat root-relative pose vectors of the position joints, joint-major, metres;
    sets: the multimodal sets of the last observed poses; subjects, sequences, actions (N,) str (empty where
    unknown); starts (N,) int64 (−1 where unknown); split: ``"test"`` or ``"validation"``.
    """

    protocol: Protocol
    skeleton: Skeleton
    split: str
    seed: torch.Tensor
    target: torch.Tensor
    sets: MultimodalSets
    subjects: np.ndarray
    sequences: np.ndarray
    starts: np.ndarray
    actions: np.ndarray

    @property
    def num_windows(self) -> int:
        return self.target.shape[0]


def _names(values, n: int, fill, dtype) -> np.ndarray:
    if values is None:
        return np.full(n, fill, dtype=dtype)
    out = np.asarray(values).astype(dtype)
    if out.shape != (n,):
        raise InputError(f"window names must have one entry a window ({n}), got shape {out.shape}")
    return out


def windows_of(
    protocol: Protocol,
    skeleton: Skeleton,
    seed: torch.Tensor,
    target: torch.Tensor,
    *,
    subjects=None,
    sequences=None,
    starts=None,
    actions=None,
    split: str = "test",
) -> ScoredWindows:
    """:class:`ScoredWindows` of flat root-relative observations (N, Ts, D) and futures (N, T, D)."""
    if seed.ndim != 3 or target.ndim != 3 or seed.shape[0] != target.shape[0] or seed.shape[2] != target.shape[2]:
        raise InputError(
            f"seed (N, Ts, D) and target (N, T, D) of the same windows expected, got {tuple(seed.shape)} and "
            f"{tuple(target.shape)}"
        )
    n = target.shape[0]
    # protocol: docs/protocols/stochastic.md#the-multimodal-ground-truth — the last observed pose of every window
    # of the set, pooled over subjects and actions, float64 distances, strictly below the threshold
    sets = multimodal_sets(seed[:, -1], threshold=settings_of(protocol).threshold)
    return ScoredWindows(
        protocol,
        skeleton,
        split,
        seed,
        target,
        sets,
        _names(subjects, n, "", str),
        _names(sequences, n, "", str),
        _names(starts, n, -1, np.int64),
        _names(actions, n, "", str),
    )


def scored_windows(samples: ProtocolSamples) -> ScoredWindows:
    """The windows of ``samples`` (joint positions in metres of every joint, a positions sampler's) as scored."""
    skeleton = samples.scoring_skeleton()
    seed, target = (positions_to_features(torch.from_numpy(x), skeleton) for x in (samples.seed, samples.target))
    return windows_of(
        samples.protocol,
        skeleton,
        seed,
        target,
        subjects=samples.subjects,
        sequences=samples.sequences,
        starts=samples.starts,
        actions=samples.actions,
        split=samples.split,
    )


def rule_masks(sets: MultimodalSets) -> dict[str, torch.Tensor]:
    """``{rule: (N,) bool}``: the windows each averaging rule averages (``skip-singletons``: |M_i| > 1)."""
    # protocol: docs/protocols/stochastic.md#averaging-rules-name-the-rule-in-every-table
    return {"all": torch.ones(sets.num_windows, dtype=torch.bool), "skip-singletons": sets.sizes > 1}


def distance_note(skeleton: Skeleton) -> str:
    """What the metres of the whole-pose metrics are, for this skeleton's scored joints."""
    joints = len(skeleton.position_joints)
    return (
        f"metres; APD, ADE, FDE, MMADE, MMFDE are L2 norms of a frame's whole pose vector ({joints} joints × 3 "
        f"values), about √{joints} ≈ {math.sqrt(joints):.1f}× a mean per-joint error; the '/joint' metrics are "
        "per-joint means"
    )


class StochasticRun:
    """Per-window metrics of K-sample predictions fed chunk by chunk (each window once, any order).

    ``windows``: the :class:`ScoredWindows`; ``fid``: :class:`FIDOptions` (FID needs a protocol that defines it);
    ``cmd``: compute CMD where the protocol names constants and the windows' sequences name their classes.
    """

    def __init__(self, windows: ScoredWindows, *, fid: FIDOptions | None = None, cmd: bool = True):
        self.windows = windows
        protocol = windows.protocol
        settings = settings_of(protocol)
        self.metrics = [m for m in family_of(protocol).metrics.values() if m.key not in _WHOLE_SET]
        self.own = [m for m in self.metrics if m.per_window is not None]
        self.masks = rule_masks(windows.sets)
        self.cmd, self.cmd_note = None, None
        constants = CMD_CONSTANTS.get(settings.cmd) if cmd else None
        if constants is not None:
            names = np.where(windows.sequences != "", windows.sequences, windows.actions)
            try:
                self.classes = action_classes(names.tolist(), constants.classes)
                self.cmd = constants
            except InputError as err:
                self.cmd_note = f"no CMD: {err}"
                warn(f"protocol {protocol.name}: {self.cmd_note}")
        self.scorer = StochasticScorer(windows.target, windows.sets, motion=self.cmd is not None, best=True)
        n = windows.num_windows
        self.values = {m.key: torch.full((n,), float("nan"), dtype=torch.float64) for m in self.own}
        self.fid = None
        if fid is not None:
            if not settings.fid:
                defined = [p.name for p in _stochastic_protocols() if p.stochastic.fid]
                raise InputError(
                    f"--fid-classifier: FID is defined on {', '.join(defined) or 'no protocol'} only (an action "
                    f"classifier of that dataset's futures), not on {protocol.name}"
                )
            classifier = load_fid_classifier(fid.classifier)
            seeds = tuple(range(fid.draws)) if fid.state == "random" else ()
            subsets = {rule: mask for rule, mask in self.masks.items() if rule != "all"}
            self.fid = FIDScorer(
                classifier, windows.target, initial_state=fid.state, seeds=seeds or (0,), subsets=subsets
            )
            self.fid_file = fid.classifier

    @property
    def num_samples(self) -> int | None:
        return self.scorer.num_samples

    def add(self, window_ids, pred: torch.Tensor) -> None:
        """Score ``pred`` (n, K, T, D) flat root-relative metres of the windows ``window_ids`` (n,)."""
        ids = torch.as_tensor(np.asarray(window_ids), dtype=torch.int64).flatten()
        pred = torch.as_tensor(pred)
        self.scorer.add(ids, pred)  # checks shapes, finiteness, each window once
        for metric in self.own:
            values = torch.as_tensor(metric.per_window(pred, self.windows.target[ids]), dtype=torch.float64)
            if values.shape != ids.shape:
                raise ValueError(f"metric {metric.key!r}: per_window gave {tuple(values.shape)}, not ({ids.numel()},)")
            self.values[metric.key][ids] = values.cpu()
        if self.fid is not None:
            self.fid.add(ids, pred)

    def result(self, *, sampling_seed: int | None = None) -> dict:
        """The result dict: both averaging rules, K, the unit, the per-window values (``posecast score --json``)."""
        windows, sets = self.windows, self.windows.sets
        protocol, skeleton = windows.protocol, windows.skeleton
        per_window = {**self.scorer.per_window(), **self.values}
        best, best_frames = self.scorer.best_samples()
        rules = {}
        for rule in AVERAGING_RULES:
            averaged = average(per_window, sets.sizes, rule=rule)
            # a rule without windows (every window a singleton) has no mean: null, "—" in the tables
            values = averaged.values if averaged.num_windows else dict.fromkeys(averaged.values)
            rules[rule] = {"num_windows": averaged.num_windows, **values}
        if self.cmd is not None:
            curves = self.scorer.motion_curves()
            for rule, mask in self.masks.items():
                kept = bool(mask.any())
                rules[rule]["cmd"] = cmd(curves[mask], self.classes[mask], constants=self.cmd.values) if kept else None
        result = {
            "protocol": protocol.name,
            "n_samples": windows.num_windows,
            "fps": protocol.fps,
            "unit": "m",
            "distance": distance_note(skeleton),
            "samples": int(self.num_samples),
            "sampling_seed": sampling_seed,
            "multimodal_threshold": sets.threshold,
            "singletons": sets.singletons.tolist(),
            # the error at each frame of each window's best sample by ADE, mean over all windows: its mean is ADE
            "per_frame": {"ade": best_frames.mean(0).tolist()},
            "per_frame_rule": "all",
            "rules": rules,
        }
        if self.cmd is not None:
            result["cmd"] = {"constants": self.cmd.label, "classes": list(self.cmd.classes)}
        elif self.cmd_note:
            result["cmd"] = {"note": self.cmd_note}
        if self.fid is not None:
            draws = {rule: self.fid.result(rule) for rule in AVERAGING_RULES if int(self.masks[rule].sum()) > 1}
            for rule in AVERAGING_RULES:
                fid = draws.get(rule, {"mean": None, "std": None})  # FID needs two windows' features at least
                rules[rule]["fid"], rules[rule]["fid_std"] = fid["mean"], fid["std"]
            result["fid"] = {
                "classifier": str(self.fid_file),
                "initial_state": self.fid.initial_state,
                "seeds": list(self.fid.seeds) if self.fid.initial_state == "random" else None,
                "draws": {rule: fid["fid"] for rule, fid in draws.items()},
            }
        known = bool((windows.starts >= 0).all()) and bool((windows.subjects != "").all())
        if known:
            result["windows_sha256"] = window_list_sha256(windows.subjects, windows.sequences, windows.starts)
        if windows.split == "test":
            _warn_unless_benchmark(protocol, windows.num_windows, result.get("windows_sha256"))
        result["windows"] = {
            "index": list(range(windows.num_windows)),
            "subject": windows.subjects.tolist(),
            "sequence": windows.sequences.tolist(),
            "start": windows.starts.tolist(),
            "multimodal_size": sets.sizes.tolist(),
            "best_sample": best.tolist(),
            **{name: values.tolist() for name, values in per_window.items()},
        }
        return result


def _warn_unless_benchmark(protocol: Protocol, count: int, sha256: str | None) -> None:
    """A warning where the scored windows are not the benchmark's: another count, or another fingerprint of the
    subjects, sequences and starts (once the windows are scored: a refused input stays one line)."""
    settings = settings_of(protocol)
    if count != settings.windows:
        warn(
            f"{count} test windows of {protocol.name} scored, the benchmark has {settings.windows}: not comparable "
            "with its published numbers"
        )
    elif settings.windows_sha256 and sha256 is not None and sha256 != settings.windows_sha256:
        warn(
            f"the {count} test windows of {protocol.name} are not the benchmark's (their subjects, sequences and "
            "starts have another fingerprint): not comparable with its published numbers"
        )


def _stochastic_protocols() -> list[Protocol]:
    from posecast.evaluation.protocols import PROTOCOLS  # the registry as it stands (one registered later counts)

    return [p for p in PROTOCOLS.values() if p.stochastic is not None]


def sampled_futures(
    forecaster, positions: np.ndarray, *, num_frames: int, num_samples: int, generator: torch.Generator
) -> Iterator[tuple[np.ndarray, torch.Tensor]]:
    """``(window ids, futures (n, K, T, D))`` of the forecaster, a model batch at a time (about 128 rows B·K):
    ``positions`` (N, Ts, J, 3) the observations in metres of every joint. The batches are the same for any caller
    with the same N and K, so one generator state gives the same futures (``Forecaster.sample_positions``). A
    deterministic model draws one future whatever K asks, so its batches are those of K = 1."""
    if not getattr(forecaster.model, "stochastic", False):
        num_samples = 1
    batch = batch_windows(num_samples)
    for begin in range(0, len(positions), batch):
        ids = np.arange(begin, min(begin + batch, len(positions)))
        seed = torch.from_numpy(np.ascontiguousarray(positions[begin : begin + batch]))
        pred = forecaster.sample_positions(seed, num_frames, num_samples, generator=generator, batch_size=batch)
        if not all_finite(pred):
            raise InputError(
                f"the model's futures of windows {ids[0]}…{ids[-1]} hold NaN or Inf values: its weights diverged"
            )
        yield ids, pred.flatten(-2)  # (n, K, T, P·3)
