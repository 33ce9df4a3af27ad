"""The training side of an experiment config: data, optimisation and evaluation settings.

Frozen dataclasses of plain types, so that OmegaConf can use them as a structured schema
(``posecast.config`` composes them with ``ModelConfig`` and applies presets and overrides).
The defaults are RNN-SPL on AMASS (SPEC §6, appendix Table 4).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field

from omegaconf import OmegaConf

from posecast.data.datasets import list_datasets
from posecast.data.normalization import NORMALIZATION_MODES
from posecast.errors import InputError
from posecast.evaluation.protocols import list_protocols
from posecast.models.config import ModelConfig
from posecast.skeleton import REPRESENTATIONS as _REPRESENTATION_SIZES
from posecast.training.losses import LOSSES
from posecast.training.sampler import WINDOW_MODES
from posecast.training.schedules import DECAY_MODES

__all__ = [
    "DataConfig",
    "TrainConfig",
    "EvalConfig",
    "ExperimentConfig",
    "REPRESENTATIONS",
    "NORMALIZATIONS",
    "PROTOCOLS",
    "LOSS_NAMES",
]

# Derived from the code that implements them, so a new one needs no second list here.
REPRESENTATIONS = tuple(_REPRESENTATION_SIZES)
NORMALIZATIONS = NORMALIZATION_MODES
PROTOCOLS = tuple(list_protocols())  # the protocol registry, posecast.evaluation.protocols
LOSS_NAMES = ("auto", *LOSSES)  # "auto": the model's default_loss
DEVICES = ("auto", "cpu", "cuda")


def _check(section: str, name: str, value, allowed) -> None:
    if value not in allowed:
        raise InputError(f"{section}.{name}={value!r}; expected one of {list(allowed)}")


@dataclass(frozen=True)
class DataConfig:
    """What the model reads.

    store: a folder made by ``posecast prepare`` (the CLI's ``--data`` sets it).
    dataset: a registered dataset (``posecast list datasets``), for the reader of the config (the store
        itself says its skeleton and frame rate).
    representation / normalization: SPEC §2 (``"xyz"``: joint positions in metres, SPEC §7);
        ``"variance"`` divides by the variance (SPL's quirk). The protocol (``eval.protocol``) picks
        the training sequences (H3.6M 3D: subjects 1, 6, 7, 8, 9).
    seed_frames, target_frames: window = seed + target (AMASS 120 + 24 at 60 fps, H3.6M 50 + 25 at 25 fps).
    windows: ``"per-sequence"`` (one random window from each sequence of a shuffled pass, an epoch),
        ``"uniform"`` (uniform over all windows of all sequences) or ``"all"`` (every window, stride 1,
        once an epoch in a shuffled order, the last incomplete batch dropped: siMLPe's loader).
    time_reversal: probability that a training window (seed and target together) is reversed in
        time (siMLPe: 0.5).
    """

    store: str = ""
    dataset: str = "amass"
    representation: str = "rotmat"
    normalization: str = "variance"
    seed_frames: int = 120
    target_frames: int = 24
    batch_size: int = 64
    windows: str = "per-sequence"
    time_reversal: float = 0.0

    def __post_init__(self):
        _check("data", "dataset", self.dataset, list_datasets())  # asked now: a dataset registered later counts
        _check("data", "representation", self.representation, REPRESENTATIONS)
        _check("data", "normalization", self.normalization, NORMALIZATIONS)
        _check("data", "windows", self.windows, WINDOW_MODES)
        for name in ("seed_frames", "target_frames", "batch_size"):
            if getattr(self, name) < 1:
                raise InputError(f"data.{name} must be positive, got {getattr(self, name)}")
        if not 0.0 <= self.time_reversal <= 1.0:
            raise InputError(f"data.time_reversal must be a probability in [0, 1], got {self.time_reversal}")


@dataclass(frozen=True)
class TrainConfig:
    """How the model is optimised (SPEC §6).

    loss: a name from ``posecast.training.losses.LOSSES``, or ``"auto"`` for the model's
        ``default_loss``; the model's ``extra_loss`` is always added.
    lr, decay, decay_rate, decay_every: Adam's learning rate ``lr · rate^floor(step/every)``
        (``"staircase"``) or ``lr · rate^epoch`` (``"epoch"``) or constant (``"none"``), or
        ``"piecewise"``: ``lr`` until step ``lr_milestones[0]``, then ``lr_values[i]`` from step
        ``lr_milestones[i]`` on (siMLPe: 3e-4, then 1e-5 from step 30,000).
    weight_decay: Adam's L2 penalty (``torch.optim.Adam(weight_decay=...)``, as siMLPe; 0 = none).
    clip: global gradient-norm clip (0 = none).
    max_steps: the most optimiser steps; validate_every, checkpoint_every: in steps (0 = only at the end).
    patience, min_improvement: early stopping (0 = never stop early); the counter resets only on a
        relative improvement above ``min_improvement``.
    steps_per_epoch: the epoch of ``decay="epoch"`` and QuaterNet's teacher-forcing decay; 0 = one
        window from every training sequence, ``ceil(sequences / batch_size)`` steps (Pavllo et al.'s
        and SPL's epoch: 123 steps on SPL's AMASS split, 3 on H3.6M; ``windows="uniform"`` keeps
        the same count).
    log_every: steps between lines of ``log.jsonl``.
    device: ``"auto"`` | ``"cpu"`` | ``"cuda"`` (each DDP rank takes its ``LOCAL_RANK``'s GPU).
    num_workers: threads that gather the next batch while the current one trains (0 = inline).
    """

    loss: str = "joint_wise"
    lr: float = 1e-3
    decay: str = "staircase"
    decay_rate: float = 0.98
    decay_every: int = 1000
    lr_milestones: list[int] = field(default_factory=list)
    lr_values: list[float] = field(default_factory=list)
    weight_decay: float = 0.0
    clip: float = 1.0
    max_steps: int = 500_000
    validate_every: int = 1000
    checkpoint_every: int = 1000
    patience: int = 20
    min_improvement: float = 0.01
    steps_per_epoch: int = 0
    log_every: int = 50
    seed: int = 1234
    num_workers: int = 0
    device: str = "auto"

    def __post_init__(self):
        _check("train", "loss", self.loss, LOSS_NAMES)
        _check("train", "decay", self.decay, DECAY_MODES)
        _check("train", "device", self.device, DEVICES)
        for name in ("lr", "decay_rate", "clip", "min_improvement"):
            if not math.isfinite(getattr(self, name)):
                raise InputError(f"train.{name} must be a finite number, got {getattr(self, name)}")
        if self.lr <= 0:
            raise InputError(f"train.lr must be positive, got {self.lr}")
        self._check_piecewise()
        if not (math.isfinite(self.weight_decay) and self.weight_decay >= 0):
            raise InputError(f"train.weight_decay must be a finite number ≥ 0, got {self.weight_decay}")
        if not 0 < self.decay_rate <= 1:
            raise InputError(
                f"train.decay_rate must lie in (0, 1] (a factor the learning rate decays by), got {self.decay_rate}"
            )
        if self.clip < 0:
            raise InputError(f"train.clip must not be negative (0 = no clipping), got {self.clip}")
        if not 0 <= self.min_improvement < 1:
            raise InputError(
                f"train.min_improvement must lie in [0, 1) (a relative improvement), got {self.min_improvement}"
            )
        for name in ("decay_every", "log_every"):
            if getattr(self, name) < 1:
                raise InputError(f"train.{name} must be positive, got {getattr(self, name)}")
        for name in (
            "max_steps",
            "validate_every",
            "checkpoint_every",
            "patience",
            "steps_per_epoch",
            "num_workers",
            "seed",
        ):
            if getattr(self, name) < 0:
                raise InputError(f"train.{name} must not be negative, got {getattr(self, name)}")

    def _check_piecewise(self) -> None:
        milestones, values = list(self.lr_milestones), list(self.lr_values)
        if len(milestones) != len(values):
            raise InputError(
                f"train.lr_milestones ({len(milestones)}) and train.lr_values ({len(values)}) "
                "must have the same length: one learning rate from each milestone on"
            )
        if self.decay == "piecewise" and not milestones:
            raise InputError(
                "train.decay=piecewise needs train.lr_milestones and train.lr_values (e.g. [30000] and [1e-5])"
            )
        if any(m < 1 for m in milestones) or any(b <= a for a, b in zip(milestones, milestones[1:])):
            raise InputError(f"train.lr_milestones must be positive steps in increasing order, got {milestones}")
        if any(not (math.isfinite(v) and v > 0) for v in values):
            raise InputError(f"train.lr_values must be positive learning rates, got {values}")


@dataclass(frozen=True)
class EvalConfig:
    """The test protocol (a name of the registry, ``posecast list protocols``); validation follows
    from it (``Protocol.validation``: AMASS the joint-angle sum over the centre validation windows;
    H3.6M and CMU the mean Euler error; 3D protocols the mean MPJPE), on its validation split.

    validation_frames: target frames scored at validation (0 = the protocol's: AMASS 24 = 400 ms,
    the others all their target frames).
    """

    protocol: str = "amass-spl"
    validation_frames: int = 0

    def __post_init__(self):
        _check("eval", "protocol", self.protocol, PROTOCOLS)
        if self.validation_frames < 0:
            raise InputError(
                f"eval.validation_frames must not be negative (0 = the protocol's), got {self.validation_frames}"
            )


@dataclass(frozen=True)
class ExperimentConfig:
    """One training run: ``name`` (the preset it came from, if any), model, data, train, eval."""

    name: str = ""
    model: ModelConfig = field(default_factory=ModelConfig)
    data: DataConfig = field(default_factory=DataConfig)
    train: TrainConfig = field(default_factory=TrainConfig)
    eval: EvalConfig = field(default_factory=EvalConfig)

    def to_dict(self) -> dict:
        return asdict(self)

    def to_yaml(self) -> str:
        """The resolved config as YAML (what ``RUN/config.yaml`` holds)."""
        return OmegaConf.to_yaml(OmegaConf.structured(self))
