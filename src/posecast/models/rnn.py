"""RNN / RNN-SPL (Aksan et al. 2019, appendix §8.1): a single recurrent cell trained with teacher
forcing on the whole sequence, predicting the next frame as a residual of the current one.

    x_t → dropout(0.1) → Linear(256) + ReLU → LSTM/GRU(1024) → head → x̂_{t+1} = x_t + head(h_t)

The loss covers every frame of seed + target; without sampling-based training, the input dropout
is what makes the model robust to its own errors at test time (appendix §8.1).
"""

from __future__ import annotations

from dataclasses import dataclass

import torch
import torch.nn.functional as F
from torch import nn

from posecast.models.base import ModelOutput, MotionModel, RecurrentConfig, make_cell, unroll
from posecast.models.dropout import Dropout
from posecast.models.heads import HeadSpec, build_head
from posecast.models.options import fraction, positive
from posecast.models.registry import register_model
from posecast.skeleton import Skeleton

__all__ = ["RNN", "RNNConfig"]


@dataclass(frozen=True)
class RNNConfig(RecurrentConfig):
    """The cell (LSTM 1024), then embed: units of the input layer ``Linear(embed) + ReLU``;
    input_dropout: dropout on the network inputs (Table 4)."""

    embed: int = positive(256)
    input_dropout: float = fraction(0.1)


@register_model("rnn", options=RNNConfig, tiny={"hidden": 8, "embed": 6, "input_dropout": 0.1})
class RNN(MotionModel):
    def __init__(self, options: RNNConfig, *, head: HeadSpec, skeleton: Skeleton, rep: str):
        super().__init__(skeleton=skeleton, rep=rep, head=head)
        self.input_dropout = Dropout(options.input_dropout)
        self.embed = nn.Linear(self.feature_size, options.embed)
        self.cell = make_cell(options.cell, options.embed, options.hidden, num_layers=options.num_layers)
        self.head = build_head(head, context_size=options.hidden, skeleton=skeleton, rep=rep)

    def _step(self, inputs: torch.Tensor, state):
        x = F.relu(self.embed(self.input_dropout(inputs)))  # (B, L, E)
        context, state = self.cell(x, state)  # (B, L, H)
        raw = self.head(context)  # (B, L, N)
        return inputs + raw, raw, state  # residual: next = input + output

    def forward(self, seed: torch.Tensor, target: torch.Tensor) -> ModelOutput:
        self._check(seed, target)
        frames = torch.cat([seed, target], dim=1)  # (B, Ts + Tt, N)
        pred, _, _ = self._step(frames[:, :-1], None)  # teacher forcing: frame t predicts frame t + 1
        return ModelOutput(pred, frames[:, 1:], seed.new_zeros(()))

    def predict(self, seed: torch.Tensor, num_frames: int) -> torch.Tensor:
        self._check(seed)
        state = self._step(seed[:, :-1], None)[2] if seed.shape[1] > 1 else None
        pred, _ = unroll(self._step, seed[:, -1:], state, num_frames=num_frames)
        return pred
