"""LTD (Mao et al., *Learning Trajectory Dependencies for Human Motion Prediction*, ICCV 2019; docs/models/gcn.md#ltd).

On the flat positions of the modelled joints (``xyz``; N = 3 × position joints = node_n, H3.6M 66), in the
authors' unit (``scale``: posecast's metres × 1000 = mm; BatchNorm and the loss are scale-sensitive):

    last I = 10 seed frames ─pad with the last frame to L = I + O = 35─► X (B, L, N)
    C = D[:dct_n] X                       (B, N, dct_n): each coordinate's trajectory, dct_n = 35 coefficients
    Ĉ = GCN(C)                            (B, N, dct_n): 12 residual graph blocks, 256 hidden, plus C
    X̂ = D[:, :dct_n]ᵀ Ĉ                    (B, L, N): all 35 frames reconstructed
    prediction = X̂[:, I:]                 the last O = 25 frames

D is the orthonormal DCT-II (``models.dct.dct_matrix``; the authors invert it, the same matrix). Training
(``forward``) returns the I reconstructed seed frames and the predicted ones beside the seed and target
frames they must match (the authors' 35 for O = 25 target frames: the loss is over all of them), in
metres: the loss is the authors' / 1000, so the presets clip the gradient norm at the authors' 1 / 1000
(Adam does not see the scale but through its ε, negligible here). 2,555,275 parameters in the paper's
configuration. More than O frames: roll-outs, each reading the last I frames so far.

``head: linear`` is the authors' output layer ``gc7``; ``head: spl`` replaces it by the SPL along the
kinematic tree, ``head: dense`` by a per-node MLP (``models/gcn.py``'s ``GRAPH_HEADS`` says what that changes
and why; the entry takes these heads alone). ``released_state_dict`` reads the
authors' checkpoints (``ckpt_best.pth.tar``).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import torch

from posecast.errors import InputError
from posecast.models.base import ModelOutput, MotionModel
from posecast.models.dct import dct_matrix
from posecast.models.gcn import GCN, GRAPH_HEADS, graph_output_layer, load_authors_checkpoint
from posecast.models.heads import HeadSpec
from posecast.models.options import Options, fraction, positive
from posecast.models.registry import Importer, register_model
from posecast.skeleton import Skeleton

__all__ = ["LTD", "LTDConfig"]


@dataclass(frozen=True)
class LTDConfig(Options):
    """input_frames I, output_frames O (the window L = I + O), dct_n coefficients kept, hidden features,
    stages (residual blocks), dropout, scale (features × scale = the network's unit; the authors' mm)."""

    input_frames: int = positive(10)
    output_frames: int = positive(25)
    dct_n: int = positive(35)
    hidden: int = positive(256)
    stages: int = positive(12)
    dropout: float = fraction(0.5)
    scale: float = positive(1000.0)  # metres → mm at the model boundary, both ways

    def __post_init__(self):
        super().__post_init__()
        if self.dct_n > self.input_frames + self.output_frames:
            raise InputError(
                f"model.ltd.dct_n={self.dct_n} exceeds the {self.input_frames + self.output_frames} frames "
                "(input_frames + output_frames) the DCT runs over"
            )


@register_model(
    "ltd",
    options=LTDConfig,
    representations=("xyz",),
    heads=tuple(GRAPH_HEADS),
    tiny={"input_frames": 2, "output_frames": 3, "dct_n": 4, "hidden": 6, "stages": 1},
    importer=Importer(
        preset="h36m3d/ltd",
        what="LTD",
        load=functools.partial(load_authors_checkpoint, prefix="gcn."),  # posecast's module holds the network as gcn
        numpy_scalars=True,
    ),
)
class LTD(MotionModel):
    def __init__(self, options: LTDConfig, *, head: HeadSpec, skeleton: Skeleton, rep: str):
        super().__init__(skeleton=skeleton, rep=rep, head=head)
        self.default_loss = "position"  # mean joint distance over all L frames, whatever the head
        self.input_frames, self.output_frames = options.input_frames, options.output_frames
        self.scale = options.scale
        frames = options.input_frames + options.output_frames
        dct = dct_matrix(frames)[: options.dct_n]  # (dct_n, L)
        self.register_buffer("dct", dct.float(), persistent=False)
        self.register_buffer("idct", dct.T.contiguous().float(), persistent=False)  # (L, dct_n)
        pad = list(range(options.input_frames)) + [options.input_frames - 1] * options.output_frames
        self.register_buffer("pad", torch.tensor(pad), persistent=False)
        last = graph_output_layer(head, options.hidden, options.dct_n, skeleton=skeleton)
        self.gcn = GCN(
            options.dct_n,
            options.hidden,
            node_n=self.feature_size,
            num_stage=options.stages,
            dropout=options.dropout,
            out_layer=last,
        )

    def frames(self, seed: torch.Tensor) -> torch.Tensor:
        """The last I seed frames ``(B, ≥I, N)`` in metres → all L reconstructed frames ``(B, L, N)`` in metres."""
        if seed.shape[1] < self.input_frames:
            raise InputError(f"LTD reads the last {self.input_frames} seed frames, got a seed of {seed.shape[1]}")
        padded = seed[:, -self.input_frames :].index_select(1, self.pad) * self.scale  # (B, L, N) mm
        coefficients = torch.matmul(self.dct, padded).transpose(1, 2)  # (B, N, dct_n)
        return torch.matmul(self.idct, self.gcn(coefficients).transpose(1, 2)) / self.scale  # (B, L, N)

    def _rollouts(self, seed: torch.Tensor, num_frames: int) -> tuple[torch.Tensor, torch.Tensor]:
        """The first window's I reconstructed seed frames and ``num_frames`` predicted ones (roll-outs of O)."""
        window, outs, done, rebuilt = seed, [], 0, None
        while done < num_frames:
            frames = self.frames(window)
            rebuilt = frames[:, : self.input_frames] if rebuilt is None else rebuilt
            outs.append(frames[:, self.input_frames :])
            done += self.output_frames
            window = torch.cat([window, outs[-1]], dim=1)
        return rebuilt, torch.cat(outs, dim=1)[:, :num_frames]

    def forward(self, seed: torch.Tensor, target: torch.Tensor) -> ModelOutput:
        self._check(seed, target)
        rebuilt, future = self._rollouts(seed, target.shape[1])
        truth = torch.cat([seed[:, -self.input_frames :], target], dim=1)
        return ModelOutput(torch.cat([rebuilt, future], dim=1), truth, seed.new_zeros(()))

    def predict(self, seed: torch.Tensor, num_frames: int) -> torch.Tensor:
        self._check(seed)
        return self._rollouts(seed, num_frames)[1]
