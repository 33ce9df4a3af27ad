"""Seq2seq / Seq2seq-SPL (Martinez et al. 2017, as in Aksan et al. 2019 appendix §8.1).

Encoder and decoder share ONE recurrent cell: the seed without its last frame sets the state, the
decoder starts from the last seed frame and predicts residuals ``x̂_{t+1} = x_t + head(h_t)``; the
loss covers the target frames. The cell reads the pose directly (no input layer).

Variants: *supervised* (the decoder reads the ground truth in training), *sampling* (it reads its
own predictions, as at test time), *dropout* (ground truth, dropout ``input_dropout`` on the inputs).
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import StrEnum

import torch

from posecast.models.base import ModelOutput, MotionModel, RecurrentConfig, make_cell, unroll
from posecast.models.dropout import Dropout
from posecast.models.heads import HeadSpec, build_head
from posecast.models.options import fraction
from posecast.models.registry import register_model
from posecast.skeleton import Skeleton

__all__ = ["Seq2seq", "Seq2seqConfig", "Seq2seqVariant"]


class Seq2seqVariant(StrEnum):
    supervised = "supervised"  # the decoder reads the ground truth in training
    sampling = "sampling"  # it reads its own predictions, as at test time
    dropout = "dropout"  # ground truth, dropout on the inputs


@dataclass(frozen=True)
class Seq2seqConfig(RecurrentConfig):
    """The shared encoder/decoder cell, then variant: see the module docstring; input_dropout:
    dropout on the inputs of the ``dropout`` variant (ignored by the others)."""

    variant: Seq2seqVariant = Seq2seqVariant.supervised
    input_dropout: float = fraction(0.0)


@register_model("seq2seq", options=Seq2seqConfig, tiny={"hidden": 8, "input_dropout": 0.1})
class Seq2seq(MotionModel):
    def __init__(self, options: Seq2seqConfig, *, head: HeadSpec, skeleton: Skeleton, rep: str):
        super().__init__(skeleton=skeleton, rep=rep, head=head)
        self.variant = options.variant
        self.input_dropout = Dropout(options.input_dropout if self.variant == Seq2seqVariant.dropout else 0.0)
        self.cell = make_cell(options.cell, self.feature_size, options.hidden, num_layers=options.num_layers)
        self.head = build_head(head, context_size=options.hidden, skeleton=skeleton, rep=rep)

    def _step(self, inputs: torch.Tensor, state):
        context, state = self.cell(self.input_dropout(inputs), state)  # (B, L, H)
        raw = self.head(context)  # (B, L, N)
        return inputs + raw, raw, state  # residual on the clean input

    def _encode(self, seed: torch.Tensor):
        if seed.shape[1] == 1:
            return None
        return self.cell(self.input_dropout(seed[:, :-1]), None)[1]  # the encoder's outputs are unused

    def forward(self, seed: torch.Tensor, target: torch.Tensor) -> ModelOutput:
        self._check(seed, target)
        num_frames = target.shape[1]
        feed_truth = self.variant != Seq2seqVariant.sampling
        pred, _ = unroll(
            self._step,
            seed[:, -1:],
            self._encode(seed),
            num_frames=num_frames,
            targets=target,
            teacher=[feed_truth] * num_frames,
        )
        return ModelOutput(pred, target, seed.new_zeros(()))

    def predict(self, seed: torch.Tensor, num_frames: int) -> torch.Tensor:
        self._check(seed)
        pred, _ = unroll(self._step, seed[:, -1:], self._encode(seed), num_frames=num_frames)
        return pred
