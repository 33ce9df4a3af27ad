"""The training side of an experiment config: data, optimisation and evaluation settings.

Frozen dataclasses, so that OmegaConf can use them as a structured schema (``posecast.config``
composes them with the model section, ``posecast.models.model_config_class``, and applies presets
and overrides). Choices are Enum fields (OmegaConf names the key and the allowed values; a checked
field holds the plain string), ranges the field rules of ``posecast.models.options``.
The defaults are RNN-SPL on AMASS (the SPL paper's appendix Table 4; docs/models/spl.md#training-recipe).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from typing import ClassVar

from omegaconf import OmegaConf

from posecast.data.datasets import list_datasets
from posecast.data.normalization import NORMALIZATION_MODES
from posecast.errors import InputError, check_choice
from posecast.evaluation.protocols import list_protocols
from posecast.models.config import ModelConfig, model_config_class
from posecast.models.options import Options, choices, non_negative, positive, probability, ranged
from posecast.skeleton import REPRESENTATIONS
from posecast.training.losses import LOSSES
from posecast.training.sampler import WINDOW_MODES
from posecast.training.schedules import DECAY_MODES

__all__ = [
    "DataConfig",
    "TrainConfig",
    "EvalConfig",
    "ExperimentConfig",
    "Representation",
    "Normalization",
    "Windows",
    "Decay",
    "Loss",
    "Device",
    "NO_PROTOCOL",
]

#: ``eval.protocol`` of a run without a test protocol (validated by the built-in criterion, not tested)
NO_PROTOCOL = "none"

# The choices, derived from the code that implements them (a new one needs no second list here);
# the schema validates them. The protocol is asked of its registry when a config is checked.
Representation = choices("Representation", REPRESENTATIONS)
Normalization = choices("Normalization", NORMALIZATION_MODES)
Windows = choices("Windows", WINDOW_MODES)
Decay = choices("Decay", DECAY_MODES)
Loss = choices("Loss", ("auto", *LOSSES))  # "auto": the model's default_loss
Device = choices("Device", ("auto", "cpu", "cuda"))


@dataclass(frozen=True)
class DataConfig(Options):
    """What the model reads.

    store: a folder made by ``posecast prepare`` (the CLI's ``--data`` sets it).
    dataset: a registered dataset (``posecast list datasets``), for the reader of the config (the store
        itself says its skeleton and frame rate).
    representation / normalization: docs/representations.md (``"xyz"``: joint positions in metres);
        ``"variance"`` divides by the variance (SPL's quirk). The protocol (``eval.protocol``) picks
        the training sequences (H3.6M 3D: subjects 1, 6, 7, 8, 9).
    seed_frames, target_frames: window = seed + target (AMASS 120 + 24 at 60 fps, H3.6M 50 + 25 at 25 fps).
    windows: ``"per-sequence"`` (one random window from each sequence of a shuffled pass, an epoch),
        ``"uniform"`` (uniform over all windows of all sequences), ``"all"`` (every window, stride 1,
        once an epoch in a shuffled order, the last incomplete batch dropped: siMLPe's loader) or
        ``"independent"`` (each window on its own: a uniform subject, a uniform sequence of it, a uniform
        start before its last window; DLow's and HumanMAC's loader).
    time_reversal: probability that a training window (seed and target together) is reversed in
        time (siMLPe: 0.5).
    batch_size: the global batch, windows a training step: under ``torchrun`` with N processes each trains
        on its ``batch_size / N`` of them (N must divide it) and the gradients are averaged, so the step
        is the one a single process takes with ``batch_size`` (a distributed run's ``config.yaml`` and
        ``log.jsonl`` say N, the backend and the rows a process).
    """

    section: ClassVar[str] = "data"
    store: str = ""
    dataset: str = "amass"
    representation: Representation = "rotmat"
    normalization: Normalization = "variance"
    seed_frames: int = positive(120)
    target_frames: int = positive(24)
    batch_size: int = positive(64)
    windows: Windows = "per-sequence"
    time_reversal: float = probability(0.0)

    def __post_init__(self):
        super().__post_init__()
        check_choice("data.dataset", self.dataset, list_datasets())  # asked now: one registered later counts too


@dataclass(frozen=True)
class TrainConfig(Options):
    """How the model is optimised (docs/models/spl.md#training-recipe).

    loss: a name from ``posecast.training.losses.LOSSES``, or ``"auto"`` for the model's
        ``default_loss``; the model's ``extra_loss`` is always added.
    lr, decay, decay_rate, decay_every: Adam's learning rate ``lr · rate^floor(step/every)``
        (``"staircase"``) or ``lr · rate^epoch`` (``"epoch"``) or constant (``"none"``), or
        ``"piecewise"``: ``lr`` until step ``lr_milestones[0]``, then ``lr_values[i]`` from step
        ``lr_milestones[i]`` on (siMLPe: 3e-4, then 1e-5 from step 30,000), or ``"linear"``: ``lr`` for
        ``lr_constant_epochs`` epochs, then ``lr · (1 − (e − c)/(lr_epochs − c + 1))`` at epoch e (DLow's:
        100 of 500 epochs constant).
    weight_decay: Adam's L2 penalty (``torch.optim.Adam(weight_decay=...)``, as siMLPe; 0 = none). Adam
        updates the parameters that require gradients (DLow's second stage freezes its VAE).
    ema, ema_start: an exponential moving average of the weights, ``w̄ ← ema · w̄ + (1 − ema) · w`` after
        every optimiser step, a plain copy for the first ``ema_start`` steps (HumanMAC: 0.995, 2,000);
        the average is what validation scores, what the checkpoints give a forecaster and what the test
        scores (0 = off).
    init_from: a checkpoint or run folder whose weights a fresh run starts from (the model's
        ``start_from``: whole weights, or DLow's stage-1 VAE under its mapping); not read on resume.
    restore_best: the run's weights are its best validated ones (``best.pt``, restored at the end); false:
        validation only watches, no ``best.pt`` is written and the run's weights are its last (the
        stochastic benchmark validates on its test split, and its authors keep their last epoch).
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

    section: ClassVar[str] = "train"
    loss: Loss = "joint_wise"
    lr: float = positive(1e-3)
    decay: Decay = "staircase"
    decay_rate: float = ranged(0.98, low=0.0, high=1.0, low_open=True)
    decay_every: int = positive(1000)
    lr_milestones: list[int] = field(default_factory=list)
    lr_values: list[float] = field(default_factory=list)
    lr_constant_epochs: int = non_negative(0)
    lr_epochs: int = non_negative(0)
    weight_decay: float = non_negative(0.0)
    clip: float = non_negative(1.0)  # 0 = no clipping
    max_steps: int = non_negative(500_000)
    validate_every: int = non_negative(1000)
    checkpoint_every: int = non_negative(1000)
    patience: int = non_negative(20)
    min_improvement: float = ranged(0.01, low=0.0, high=1.0, high_open=True)  # a relative improvement
    steps_per_epoch: int = non_negative(0)
    log_every: int = positive(50)
    seed: int = non_negative(1234)
    num_workers: int = non_negative(0)
    device: Device = "auto"
    ema: float = ranged(0.0, low=0.0, high=1.0, high_open=True)  # 0 = no average
    ema_start: int = non_negative(0)
    init_from: str = ""
    restore_best: bool = True

    def __post_init__(self):
        super().__post_init__()
        self._check_piecewise()
        if self.decay == "linear" and not (self.lr_epochs >= 1 and self.lr_constant_epochs <= self.lr_epochs):
            raise InputError(
                f"train.decay=linear needs train.lr_epochs >= 1 and train.lr_constant_epochs <= it, got "
                f"{self.lr_epochs} and {self.lr_constant_epochs} (DLow: 500 and 100)"
            )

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
class EvalConfig(Options):
    """The test protocol (a name of the registry, ``posecast list protocols``); validation follows
    from it (``Protocol.validation``: AMASS the joint-angle sum over the centre validation windows;
    H3.6M and CMU the mean Euler error; 3D protocols the mean MPJPE), on its validation split.

    ``protocol: none`` (:data:`NO_PROTOCOL`): no protocol — a positions (``xyz``) model trains on the store's
    train split, validates with the built-in best-of-K ADE (``posecast.training.validation``) and is not
    tested (the stochastic presets, until the stochastic protocols are registered).

    validation_frames: target frames scored at validation (0 = the protocol's: AMASS 24 = 400 ms,
    the others all their target frames; without a protocol, ``data.target_frames``).
    samples: K, the futures a stochastic model draws a window at validation without a protocol (a
        deterministic model draws one).
    validation_windows: windows scored at validation without a protocol, spread evenly over the
        validation split (0 = all).
    """

    section: ClassVar[str] = "eval"
    protocol: str = "amass-spl"
    validation_frames: int = non_negative(0)  # 0 = the protocol's
    samples: int = positive(50)
    validation_windows: int = non_negative(0)  # 0 = all

    def __post_init__(self):
        super().__post_init__()
        # asked now: one registered later trains too
        check_choice("eval.protocol", self.protocol, [*list_protocols(), NO_PROTOCOL])

    @property
    def has_protocol(self) -> bool:
        return self.protocol != NO_PROTOCOL


@dataclass(frozen=True)
class ExperimentConfig:
    """One training run: ``name`` (the preset it came from, if any), model, data, train, eval."""

    name: str = ""
    model: ModelConfig = field(default_factory=lambda: model_config_class()())  # the registries' sections now
    data: DataConfig = field(default_factory=DataConfig)
    train: TrainConfig = field(default_factory=TrainConfig)
    eval: EvalConfig = field(default_factory=EvalConfig)

    def to_dict(self) -> dict:
        """Plain nested types (what a checkpoint stores; ``posecast.config.config_from_dict`` reads it)."""
        return asdict(self)

    def to_yaml(self) -> str:
        """The resolved config as YAML (what ``RUN/config.yaml`` holds)."""
        return OmegaConf.to_yaml(OmegaConf.structured(self))
