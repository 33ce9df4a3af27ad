"""The training side of an experiment config: data, optimisation and evaluation settings.

Frozen dataclasses of plain types, so that OmegaConf can use them as a structured schema
(``posecast.config`` composes them with ``ModelConfig`` and applies presets and overrides).
The defaults are RNN-SPL on AMASS (SPEC §6, appendix Table 4).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field

from omegaconf import OmegaConf

from posecast.data.normalization import NORMALIZATION_MODES
from posecast.errors import InputError
from posecast.models.config import ModelConfig
from posecast.rotations import REPRESENTATION_SIZES
from posecast.training.losses import LOSSES
from posecast.training.sampler import WINDOW_MODES
from posecast.training.schedules import DECAY_MODES

__all__ = ["DataConfig", "TrainConfig", "EvalConfig", "ExperimentConfig", "REPRESENTATIONS", "NORMALIZATIONS",
           "PROTOCOLS", "LOSS_NAMES"]

# Derived from the code that implements them, so a new one needs no second list here.
REPRESENTATIONS = tuple(REPRESENTATION_SIZES)
NORMALIZATIONS = NORMALIZATION_MODES
PROTOCOLS = ("amass-spl", "bvh-spl", "h36m-srnn", "h36m-256")
LOSS_NAMES = ("auto", *LOSSES)  # "auto": the model's default_loss


def _check(section: str, name: str, value, allowed) -> None:
    if value not in allowed:
        raise InputError(f"{section}.{name}={value!r}; expected one of {list(allowed)}")


@dataclass(frozen=True)
class DataConfig:
    """What the model reads.

    store: a folder made by ``posecast prepare`` (the CLI's ``--data`` sets it).
    dataset: ``"amass"`` | ``"h36m"`` | ``"cmu"`` | ``"bvh"`` | ``"synthetic"``, for the reader of the config (the store
        itself says its skeleton and frame rate).
    representation / normalization: SPEC §2; ``"variance"`` divides by the variance (SPL's quirk).
    seed_frames, target_frames: window = seed + target (AMASS 120 + 24 at 60 fps, H3.6M 50 + 25 at 25 fps).
    windows: ``"per-sequence"`` (one random window from each sequence of a shuffled pass, an epoch)
        or ``"uniform"`` (uniform over all windows of all sequences).
    """

    store: str = ""
    dataset: str = "amass"
    representation: str = "rotmat"
    normalization: str = "variance"
    seed_frames: int = 120
    target_frames: int = 24
    batch_size: int = 64
    windows: str = "per-sequence"

    def __post_init__(self):
        _check("data", "representation", self.representation, REPRESENTATIONS)
        _check("data", "normalization", self.normalization, NORMALIZATIONS)
        _check("data", "windows", self.windows, WINDOW_MODES)
        for name in ("seed_frames", "target_frames", "batch_size"):
            if getattr(self, name) < 1:
                raise InputError(f"data.{name} must be positive, got {getattr(self, name)}")


@dataclass(frozen=True)
class TrainConfig:
    """How the model is optimised (SPEC §6).

    loss: a name from ``posecast.training.losses.LOSSES``, or ``"auto"`` for the model's
        ``default_loss``; the model's ``extra_loss`` is always added.
    lr, decay, decay_rate, decay_every: Adam's learning rate ``lr · rate^floor(step/every)``
        (``"staircase"``) or ``lr · rate^epoch`` (``"epoch"``) or constant (``"none"``).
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
        if self.lr <= 0:
            raise InputError(f"train.lr must be positive, got {self.lr}")
        for name in ("decay_every", "log_every"):
            if getattr(self, name) < 1:
                raise InputError(f"train.{name} must be positive, got {getattr(self, name)}")
        for name in ("max_steps", "validate_every", "checkpoint_every", "patience", "steps_per_epoch", "num_workers"):
            if getattr(self, name) < 0:
                raise InputError(f"train.{name} must not be negative, got {getattr(self, name)}")


@dataclass(frozen=True)
class EvalConfig:
    """The test protocol of SPEC §5; validation follows from it (AMASS: joint-angle sum over the
    centre validation windows; H3.6M: mean SRNN Euler error).

    validation_frames: target frames scored at validation (0 = data.target_frames; AMASS 24 = 400 ms).
    """

    protocol: str = "amass-spl"
    validation_frames: int = 0

    def __post_init__(self):
        _check("eval", "protocol", self.protocol, PROTOCOLS)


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
