"""The model configuration: one frozen dataclass of plain types, composable as an OmegaConf structured config."""

from __future__ import annotations

import math
from dataclasses import dataclass

from posecast.errors import InputError

__all__ = ["ModelConfig", "CELLS", "HEADS", "SPL_VARIANTS", "SPL_TREES", "SEQ2SEQ_VARIANTS", "SIMLPE_HEAD_ON"]

CELLS = ("lstm", "gru")
HEADS = ("dense", "linear", "spl")
SPL_VARIANTS = ("sparse", "dense", "indep")
SPL_TREES = ("kinematic", "random", "reverse")
SEQ2SEQ_VARIANTS = ("supervised", "sampling", "dropout")
SIMLPE_HEAD_ON = ("coefficients", "frames")


@dataclass(frozen=True)
class ModelConfig:
    """Everything that decides a model's architecture (the defaults are RNN-SPL on AMASS, Table 4).

    backbone: a name from ``posecast.models.list_models()``.
    cell, hidden, num_layers: the recurrent cell (``"lstm"`` | ``"gru"``), its units and depth
        (QuaterNet: ``"gru"``, 1000, 2; the others use one layer).
    embed: units of the RNN's input layer ``Linear(embed) + ReLU`` (RNN only).
    input_dropout: dropout on the network inputs (RNN always; Seq2seq only for the ``"dropout"`` variant).
    head: the output layer, ``"dense"`` = ``Linear(head_hidden)-ReLU-Linear(N)``, ``"linear"`` =
        ``Linear(N)``, ``"spl"`` = the structured prediction layer.
    head_hidden: hidden units of the dense head (960 on AMASS).
    spl_variant: ``"sparse"`` (a joint reads its parent's prediction), ``"dense"`` (all its ancestors',
        nearest first) or ``"indep"`` (none).
    spl_tree: the tree the variant follows: ``"kinematic"``, ``"random"`` (the kinematic tree's shape
        with the joints relabelled by a permutation drawn from ``spl_tree_seed``) or ``"reverse"`` (a
        joint reads its children, or all its descendants). Ignored for ``"indep"``.
    spl_hidden: hidden units of each joint's MLP (64 or 128).
    seq2seq_variant: ``"supervised"`` (ground truth fed to the decoder), ``"sampling"`` (own
        predictions fed back in training) or ``"dropout"`` (ground truth, dropout on the inputs).
    teacher_forcing_ratio, teacher_forcing_decay: QuaterNet's initial probability of feeding the
        ground truth at a target step, and its factor after every epoch.
    norm_penalty: QuaterNet's weight on ``mean((‖out‖² − 1)²)``.
    simlpe_frames, simlpe_blocks, simlpe_out: siMLPe's input frames (the DCT length), blocks and
        frames a roll-out predicts (SPEC §8: 50, 48, 10).
    simlpe_head_on: where siMLPe's output layer runs: ``"coefficients"`` (each DCT coefficient row,
        siMLPe's ``fc_out``) or ``"frames"`` (each decoded future frame; siMLPe-SPL).
    """

    backbone: str = "rnn"
    cell: str = "lstm"
    hidden: int = 1024
    num_layers: int = 1
    embed: int = 256
    input_dropout: float = 0.1
    head: str = "spl"
    head_hidden: int = 960
    spl_variant: str = "dense"
    spl_tree: str = "kinematic"
    spl_tree_seed: int = 0
    spl_hidden: int = 64
    seq2seq_variant: str = "supervised"
    teacher_forcing_ratio: float = 1.0
    teacher_forcing_decay: float = 0.98
    norm_penalty: float = 0.01
    simlpe_frames: int = 50
    simlpe_blocks: int = 48
    simlpe_out: int = 10
    simlpe_head_on: str = "coefficients"

    def __post_init__(self):
        for name, allowed in (
            ("cell", CELLS),
            ("head", HEADS),
            ("spl_variant", SPL_VARIANTS),
            ("spl_tree", SPL_TREES),
            ("seq2seq_variant", SEQ2SEQ_VARIANTS),
            ("simlpe_head_on", SIMLPE_HEAD_ON),
        ):
            if getattr(self, name) not in allowed:
                raise InputError(f"model config: {name}={getattr(self, name)!r}; expected one of {list(allowed)}")
        for name in ("hidden", "num_layers", "embed", "head_hidden", "spl_hidden"):
            if getattr(self, name) < 1:
                raise InputError(f"model config: {name} must be positive, got {getattr(self, name)}")
        if not 0.0 <= self.input_dropout < 1.0:
            raise InputError(f"model config: input_dropout must be in [0, 1), got {self.input_dropout}")
        if not 0.0 <= self.teacher_forcing_ratio <= 1.0:
            raise InputError(f"model config: teacher_forcing_ratio must be in [0, 1], got {self.teacher_forcing_ratio}")
        if self.spl_tree_seed < 0:
            raise InputError(f"model config: spl_tree_seed must not be negative, got {self.spl_tree_seed}")
        if not 0.0 < self.teacher_forcing_decay <= 1.0:
            raise InputError(f"model config: teacher_forcing_decay must be in (0, 1], got {self.teacher_forcing_decay}")
        if not (math.isfinite(self.norm_penalty) and self.norm_penalty >= 0):
            raise InputError(f"model config: norm_penalty must be a finite number ≥ 0, got {self.norm_penalty}")
        for name in ("simlpe_frames", "simlpe_out"):
            if getattr(self, name) < 1:
                raise InputError(f"model config: {name} must be positive, got {getattr(self, name)}")
        if self.simlpe_blocks < 0:
            raise InputError(f"model config: simlpe_blocks must not be negative, got {self.simlpe_blocks}")
        if self.simlpe_out > self.simlpe_frames:
            raise InputError(
                f"model config: simlpe_out={self.simlpe_out} frames cannot exceed the "
                f"simlpe_frames={self.simlpe_frames} a roll-out decodes"
            )
