"""The plain output layers: ``Linear(hidden)-ReLU-Linear(N)`` and a single ``Linear(N)``."""

from __future__ import annotations

from dataclasses import dataclass

import torch
import torch.nn.functional as F
from torch import nn

from posecast.models.heads.registry import out_size, register_head
from posecast.models.options import Options, positive
from posecast.skeleton import Skeleton

__all__ = ["DenseHead", "LinearHead", "DenseConfig"]


@dataclass(frozen=True)
class DenseConfig(Options):
    """hidden: units of the dense head's hidden layer (960 on AMASS, Table 4)."""

    hidden: int = positive(960)


class DenseHead(nn.Module):
    """Context ``(..., C)`` → ``(..., N)`` through ``Linear(hidden)-ReLU-Linear(N)``.

    With biases on both layers: RNN = 34,816 (input layer) + 5,246,976 (LSTM, one bias) +
    984,000 (Linear 1024→960) + 129,735 (Linear 960→135) = 6,395,527, the authors' count
    (docs/models/spl.md#parameter-counts).
    """

    def __init__(self, context_size: int, out_size: int, *, hidden: int = 960):
        super().__init__()
        self.hidden = nn.Linear(context_size, hidden)
        self.out = nn.Linear(hidden, out_size)

    def forward(self, context: torch.Tensor) -> torch.Tensor:
        return self.out(F.relu(self.hidden(context)))


class LinearHead(nn.Module):
    """Context ``(..., C)`` → ``(..., N)`` through one ``Linear`` (Martinez's Seq2seq, Pavllo's QuaterNet)."""

    def __init__(self, context_size: int, out_size: int):
        super().__init__()
        self.out = nn.Linear(context_size, out_size)

    def forward(self, context: torch.Tensor) -> torch.Tensor:
        return self.out(context)


@register_head("dense", options=DenseConfig, tiny={"hidden": 10})
def _dense(options: DenseConfig, *, context_size: int, skeleton: Skeleton, rep: str) -> DenseHead:
    return DenseHead(context_size, out_size(skeleton, rep), hidden=options.hidden)


@register_head("linear")
def _linear(options: None, *, context_size: int, skeleton: Skeleton, rep: str) -> LinearHead:
    return LinearHead(context_size, out_size(skeleton, rep))
