"""QuaterNet / QuaterNet-SPL (Pavllo et al. 2018, as in Aksan et al. 2019 appendix §8.1).

Quaternions (w first), no normalization. Two stacked GRUs (1000 units) start from a learned state;
the seed without its last frame sets the state, then every step predicts ``out = head(h_t)`` and

    q̂_{t+1} = normalize(out ⊗ q_t)        (per joint, Hamilton product)

with the penalty ``norm_penalty · mean((‖out‖² − 1)²)`` on the raw output as ``extra_loss``. In
training each target step reads the ground truth with probability ``teacher_forcing_ratio`` (one
draw a step for the whole batch), else the previous prediction; the ratio decays by
``teacher_forcing_decay`` after every epoch. In eval mode ``forward`` reads the ground truth.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch
from torch import nn

from posecast.models.base import Cell, ModelOutput, MotionModel, RecurrentConfig, make_cell, unroll
from posecast.models.heads import HeadSpec, build_head
from posecast.models.options import non_negative, positive, probability, ranged
from posecast.models.registry import register_model
from posecast.rotations import quat_multiply, quat_normalize
from posecast.skeleton import Skeleton

__all__ = ["QuaterNet", "QuaterNetConfig"]


@dataclass(frozen=True)
class QuaterNetConfig(RecurrentConfig):
    """cell, hidden, num_layers: the stacked cells (Pavllo et al.: GRU, 1000, 2); teacher_forcing_ratio,
    teacher_forcing_decay: the initial probability of reading the ground truth at a target step and
    its factor after every epoch; norm_penalty: the weight on ``mean((‖out‖² − 1)²)``."""

    cell: Cell = Cell.gru
    hidden: int = positive(1000)
    num_layers: int = positive(2)
    teacher_forcing_ratio: float = probability(1.0)
    teacher_forcing_decay: float = ranged(0.98, low=0.0, high=1.0, low_open=True)
    norm_penalty: float = non_negative(0.01)


@register_model("quaternet", options=QuaterNetConfig, representations=("quat",), tiny={"hidden": 8, "num_layers": 2})
class QuaterNet(MotionModel):
    default_loss = "euler"

    def __init__(self, options: QuaterNetConfig, *, head: HeadSpec, skeleton: Skeleton, rep: str):
        super().__init__(skeleton=skeleton, rep=rep)
        self.cell = make_cell(options.cell, self.feature_size, options.hidden, num_layers=options.num_layers)
        self.initial_state = nn.Parameter(0.01 * torch.randn(options.num_layers, 1, options.hidden))  # learned h0
        self.head = build_head(head, context_size=options.hidden, skeleton=skeleton, rep=rep)
        self.norm_penalty = options.norm_penalty
        self.teacher_forcing_ratio = options.teacher_forcing_ratio
        self.teacher_forcing_decay = options.teacher_forcing_decay

    def _start(self, seed: torch.Tensor):
        state = self.initial_state.expand(-1, seed.shape[0], -1).contiguous()  # (L, B, H)
        if isinstance(self.cell, nn.LSTM):  # a learned hidden state; the cell state starts at zero
            state = (state, torch.zeros_like(state))
        if seed.shape[1] > 1:
            state = self.cell(seed[:, :-1], state)[1]
        return state

    def _step(self, inputs: torch.Tensor, state):
        context, state = self.cell(inputs, state)  # (B, L, H)
        raw = self.head(context)  # (B, L, K·4)
        shape = (*inputs.shape[:-1], self.num_joints, 4)
        pred = quat_normalize(quat_multiply(raw.view(shape), inputs.view(shape)))  # (B, L, K, 4)
        return pred.flatten(-2), raw, state

    def forward(self, seed: torch.Tensor, target: torch.Tensor) -> ModelOutput:
        self._check(seed, target)
        num_frames = target.shape[1]
        if self.training:
            teacher = (torch.rand(num_frames) < self.teacher_forcing_ratio).tolist()
        else:
            teacher = [True] * num_frames
        pred, raw = unroll(
            self._step, seed[:, -1:], self._start(seed), num_frames=num_frames, targets=target, teacher=teacher
        )
        return ModelOutput(pred, target, self._penalty(raw))

    def predict(self, seed: torch.Tensor, num_frames: int) -> torch.Tensor:
        self._check(seed)
        pred, _ = unroll(self._step, seed[:, -1:], self._start(seed), num_frames=num_frames)
        return pred

    def _penalty(self, raw: torch.Tensor) -> torch.Tensor:
        squared_norm = raw.unflatten(-1, (self.num_joints, 4)).square().sum(-1)  # (B, T, K)
        return self.norm_penalty * (squared_norm - 1).square().mean()

    def on_epoch_end(self) -> None:
        self.teacher_forcing_ratio *= self.teacher_forcing_decay

    # The ratio is training state: it travels in the state dict so that a resumed run continues it.
    def get_extra_state(self) -> dict:
        return {"teacher_forcing_ratio": self.teacher_forcing_ratio}

    def set_extra_state(self, state: dict) -> None:
        self.teacher_forcing_ratio = float(state["teacher_forcing_ratio"])
