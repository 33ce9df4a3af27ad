"""HisRepItself (Mao et al., *History Repeats Itself: Human Motion Prediction via Motion Attention*,
ECCV 2020; docs/models/gcn.md#hisrepitself).

On the flat positions of the modelled joints (``xyz``, N = node_n, H3.6M 66) in the authors' mm
(``scale`` × posecast's metres). With history length T (50), kernel M (10), O frames a roll-out (10),
L = M + O (20), D the orthonormal DCT-II of L frames cut to its first dct_n (20) rows:

    keys     K_j = convK(X[j : j+M] / 1000)          j = 0 … T−L   (from the first T − O frames)
    values   V_j = D X[j : j+L]                      (N · dct_n each, coordinate-major)
    query    q   = convQ(X[T−M : T] / 1000)
    att_j    = (q·K_j + 1e-15) / Σ_j (q·K_j + 1e-15) (normalised by the sum, not a softmax)
    input    [D P, Σ_j att_j V_j]                    (B, N, 2·dct_n), P = the last M frames padded by the last to L
    output   X̂ = D[:, :dct_n]ᵀ GCN(input)[..., :dct_n]   (B, L, N); its last O frames are the next O

convK/convQ: Conv1d(N → d_model, M/2 + 1) → ReLU → Conv1d(d_model → d_model, M/2) → ReLU, no bias
(kernels 6 and 5: one vector per M = 10 frames). GCN: ``models/gcn.py`` with input 2·dct_n, 12 stages,
d_model hidden, dropout 0.3. 3,415,952 parameters in the paper's configuration.

Roll-outs (``AttModel.forward``): each appends its O frames to the history, and the keys and values
gain the O windows that now fit (the sub-sequences starting at T−L+1 … T+O−L). The authors compute
the new windows with M in place of O, the same for their only setting O = M = 10. Training
(``forward``) runs the roll-outs the target needs (one for the authors' 10 frames) and returns the
first one's M reconstructed seed frames and the predicted frames beside the last M seed frames and the
target (the authors' 20), in metres: the loss is the authors' / 1000, and so is the presets' clip.

``head: linear`` is the authors' ``gc7``; ``head: spl`` the SPL (``models/gcn.py``).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import torch
from torch import nn

from posecast.errors import InputError
from posecast.models.base import ModelOutput, MotionModel
from posecast.models.dct import dct_matrix
from posecast.models.gcn import GCN, GRAPH_HEADS, graph_output_layer, load_authors_checkpoint
from posecast.models.heads import HeadSpec
from posecast.models.options import Options, fraction, positive
from posecast.models.registry import Importer, register_model
from posecast.skeleton import Skeleton

__all__ = ["HisRep", "HisRepConfig"]

_KEY_SCALE = 1000.0  # the authors divide the mm inputs of convK/convQ by 1000


@dataclass(frozen=True)
class HisRepConfig(Options):
    """input_frames T (history), out O (frames a roll-out), kernel M (frames a key), dct_n, d_model,
    stages, dropout, scale (features × scale = the network's unit; the authors' mm)."""

    input_frames: int = positive(50)
    out: int = positive(10)
    kernel: int = positive(10)
    dct_n: int = positive(20)
    d_model: int = positive(256)
    stages: int = positive(12)
    dropout: float = fraction(0.3)
    scale: float = positive(1000.0)  # metres → mm at the model boundary, both ways

    def __post_init__(self):
        super().__post_init__()
        if self.kernel < 2:
            raise InputError(f"model.hisrep.kernel={self.kernel}: a key needs at least 2 frames")
        if self.dct_n > self.kernel + self.out:
            raise InputError(f"model.hisrep.dct_n={self.dct_n} exceeds the kernel + out = {self.kernel + self.out}")
        if self.input_frames < self.kernel + self.out:  # one key from the first T − O frames, one value
            raise InputError(
                f"model.hisrep.input_frames={self.input_frames} is too short for kernel {self.kernel} and out "
                f"{self.out} (at least {self.kernel + self.out} frames: one key and one value)"
            )


def _encoder(channels: int, d_model: int, kernel: int) -> nn.Sequential:
    first = kernel // 2 + 1  # 6 and 5 for M = 10: one output per M frames
    return nn.Sequential(
        nn.Conv1d(channels, d_model, first, bias=False),
        nn.ReLU(),
        nn.Conv1d(d_model, d_model, kernel - first + 1, bias=False),
        nn.ReLU(),
    )


@register_model(
    "hisrep",
    options=HisRepConfig,
    representations=("xyz",),
    heads=tuple(GRAPH_HEADS),
    tiny={"input_frames": 4, "out": 2, "kernel": 2, "dct_n": 3, "d_model": 6, "stages": 1},
    importer=Importer(
        preset="h36m3d/hisrep",
        what="HisRepItself",
        load=functools.partial(load_authors_checkpoint, prefix=""),
        numpy_scalars=True,
    ),
)
class HisRep(MotionModel):
    def __init__(self, options: HisRepConfig, *, head: HeadSpec, skeleton: Skeleton, rep: str):
        super().__init__(skeleton=skeleton, rep=rep, head=head)
        self.default_loss = "position"  # mean joint distance over the L frames, whatever the head
        self.input_frames, self.out, self.kernel, self.dct_n = (
            options.input_frames,
            options.out,
            options.kernel,
            options.dct_n,
        )
        self.scale = options.scale
        self.window = options.kernel + options.out  # L
        dct = dct_matrix(self.window)[: options.dct_n]
        self.register_buffer("dct", dct.float(), persistent=False)  # (dct_n, L)
        self.register_buffer("idct", dct.T.contiguous().float(), persistent=False)  # (L, dct_n)
        pad = list(range(-options.kernel, 0)) + [-1] * options.out
        self.register_buffer("pad", torch.tensor(pad), persistent=False)
        n = self.feature_size
        self.convQ = _encoder(n, options.d_model, options.kernel)  # noqa: N815  (the authors' key names)
        self.convK = _encoder(n, options.d_model, options.kernel)  # noqa: N815
        last = graph_output_layer(head, options.d_model, 2 * options.dct_n, skeleton=skeleton)
        self.gcn = GCN(
            2 * options.dct_n,
            options.d_model,
            node_n=n,
            num_stage=options.stages,
            dropout=options.dropout,
            out_layer=last,
        )

    def _keys(self, frames: torch.Tensor) -> torch.Tensor:
        """``(B, F, N)`` mm → ``(B, d_model, F − M + 1)``: one key per M-frame sub-sequence."""
        return self.convK(frames.transpose(1, 2) / _KEY_SCALE)

    def _values(self, frames: torch.Tensor) -> torch.Tensor:
        """``(B, F, N)`` → ``(B, F − L + 1, N·dct_n)``: the DCT of each L-frame sub-sequence, coordinate-major."""
        windows = frames.unfold(1, self.window, 1)  # (B, V, N, L)
        return torch.matmul(windows, self.dct.T).flatten(2)  # (B, V, N·dct_n)

    def rollouts(self, seed: torch.Tensor, count: int) -> torch.Tensor:
        """The last T seed frames ``(B, ≥T, N)`` in metres → ``count`` roll-outs ``(B, count, L, N)`` in mm."""
        if seed.shape[1] < self.input_frames:
            raise InputError(f"HisRep reads the last {self.input_frames} seed frames, got a seed of {seed.shape[1]}")
        history = seed[:, -self.input_frames :] * self.scale  # (B, T, N)
        batch, length, n = history.shape
        keys = self._keys(history[:, : length - self.out])  # (B, d, T − L + 1)
        values = self._values(history)  # (B, T − L + 1, N·dct_n)
        outs = []
        for i in range(count):
            query = self.convQ(history[:, -self.kernel :].transpose(1, 2) / _KEY_SCALE)  # (B, d, 1)
            score = torch.matmul(query.transpose(1, 2), keys) + 1e-15  # (B, 1, V)
            attended = torch.matmul(score / score.sum(dim=2, keepdim=True), values).view(batch, n, self.dct_n)
            padded = torch.matmul(self.dct, history.index_select(1, self.pad + history.shape[1])).transpose(1, 2)
            out = self.gcn(torch.cat([padded, attended], dim=-1))  # (B, N, 2·dct_n)
            frames = torch.matmul(self.idct, out[:, :, : self.dct_n].transpose(1, 2))  # (B, L, N)
            outs.append(frames)
            if i + 1 < count:  # the history grows by O frames; keys and values by the O windows that now fit
                old = history.shape[1]
                history = torch.cat([history, frames[:, -self.out :]], dim=1)
                first = old - self.window + 1
                keys = torch.cat([keys, self._keys(history[:, first : history.shape[1] - self.out])], dim=2)
                values = torch.cat([values, self._values(history[:, first:])], dim=1)
        return torch.stack(outs, dim=1)

    def _predicted(self, seed: torch.Tensor, num_frames: int) -> tuple[torch.Tensor, torch.Tensor]:
        """The first roll-out's M reconstructed seed frames and ``num_frames`` predicted ones, in metres."""
        outs = self.rollouts(seed, -(-num_frames // self.out)) / self.scale  # (B, count, L, N)
        return outs[:, 0, : self.kernel], outs[:, :, -self.out :].flatten(1, 2)[:, :num_frames]

    def forward(self, seed: torch.Tensor, target: torch.Tensor) -> ModelOutput:
        self._check(seed, target)
        rebuilt, future = self._predicted(seed, target.shape[1])
        truth = torch.cat([seed[:, -self.kernel :], target], dim=1)
        return ModelOutput(torch.cat([rebuilt, future], dim=1), truth, seed.new_zeros(()))

    def predict(self, seed: torch.Tensor, num_frames: int) -> torch.Tensor:
        self._check(seed)
        return self._predicted(seed, num_frames)[1]
