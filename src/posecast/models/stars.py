"""STARS (Xu, Wang, Gui, *Diverse Human Motion Prediction Guided by Multi-Level Spatial-Temporal Anchors*,
ECCV 2022; MIT): its diverse-prediction network, posecast's own implementation of docs/models/stars.md.

N windows, C channels, n DCT coefficients, V joints (the skeleton's position joints: HumanEva-I 14,
Human3.6M 16), K = 5 · 10 = 50 futures a window, L = t_his + t_pred frames:

    seed (N, ≥t_his, 3V) joint-major ─last t_his frames, the last one repeated to L─► (N, L, 3V)
      ─coordinate-major (channel c·V + v), first n DCT rows─► res (N, 3, n, V)
      ─blocks 0–2─► h (N, 128, n, V)
      ─h + T1[a] + A1[b], a < 5, b < 10: sample m1 = 10a + b─► (50N, 128, n, V)
      ─block 3─► u (50N, 64, n, V)
      ─μ, log σ² = Linear(mean over (n, V) of block(u)) (e_mu, e_logvar), z = μ + ε σ, ε ~ N(0, 1) (50N, 64, n, V)
      ─block 4 on [u, z]─► (50N, 128, n, V)
      ─sample m2 = 5b + a takes m1 = 10a + b, + T2[b] + A2[a]─► blocks 5–7 ─+ res─► (50N, 3, n, V)
      ─inverse DCT (first n columns of Dᵀ)─► (50N, L, 3V) ─joint-major, frames t_his … L−1─► (N, 50, t_pred, 3V)

A block, x (N, C_in, n, V): ``r = residual(x)`` (1×1 conv + batch norm where the channels change, else x);
``x ← x`` mixed over the coefficients by ``T (V, n, n)`` (one matrix a joint), then over the joints by
``A (n, V, V)`` (one matrix a coefficient; ``A ⊙ S`` in blocks 1, 2, 4, 6, S the skeleton mask of
:func:`skeleton_mask`); ``x ← Dropout(BN(Conv_(3,1)(x)))``; out ``PReLU(x + r)``. Blocks 4 and 6 share block 2's
``A``, block 5 block 3's (the released files store equal copies; :func:`load_released` checks them).

The only randomness is ε: :meth:`STARS.sample` draws it from the caller's generator, so a generator state fixes
the futures; with the released HumanEva-I weights σ ≈ 1e-4 and the diversity comes from the 50 anchor pairs.
:meth:`STARS.predict` is the first future (anchors a = b = 0) with ε = 0: a deterministic motion the network does
draw, for the commands that show one future (render, export, view); scores of a diverse model need all K.

posecast does not train STARS: its objective (best-of-50 and multimodal reconstruction, a diversity term,
limb and joint-angle constraints, a normalising-flow pose prior) is not implemented, so :meth:`STARS.forward`
and :meth:`STARS.check_config` refuse; :func:`read_released` / :func:`load_released` read the authors' weights.

The DCT is ``posecast.models.dct.dct_matrix`` (the one orthonormal DCT-II of the GCN line and siMLPe).
"""

from __future__ import annotations

import collections
import io
import math
from dataclasses import dataclass
from pathlib import Path
from typing import ClassVar, NamedTuple

import torch
import torch.nn.functional as F
from torch import nn

from posecast.errors import InputError
from posecast.fileio import load_restricted_pickle
from posecast.models.base import ModelOutput, MotionModel, load_checked, standard_normal
from posecast.models.dct import dct_matrix
from posecast.models.dropout import Dropout
from posecast.models.heads import HeadSpec
from posecast.models.options import Options, fraction, non_negative, positive
from posecast.models.registry import Importer, register_model
from posecast.skeleton import Skeleton, get_skeleton

__all__ = [
    "STARS",
    "STARSConfig",
    "STARS_SAMPLES",
    "ReleasedSTARS",
    "skeleton_mask",
    "read_released",
    "released_config",
    "load_released",
]

TEMPORAL_ANCHORS, SPATIAL_ANCHORS = 5, 10  # T1/A2 and A1/T2: 5 × 10 anchor pairs
STARS_SAMPLES = TEMPORAL_ANCHORS * SPATIAL_ANCHORS  # K = 50 futures a window
_MASKED = (1, 2, 4, 6)  # blocks whose joint mixing is A ⊙ S
_SHARED_A = {4: 2, 6: 2, 5: 3}  # block → the block whose A it uses
_NOT_TRAINED = (
    "model.backbone=stars: posecast does not implement STARS's training objective; "
    "`posecast import stars` loads its released weights"
)


@dataclass(frozen=True)
class STARSConfig(Options):
    """dct_n: DCT coefficients kept (HumanEva-I 8, Human3.6M 20); joints: V (0: the skeleton's position joints;
    else it must equal their number); t_his → t_pred frames (15 → 60, 25 → 100); channels: the widths of blocks
    0–6 (block 7 outputs the 3 coordinates; block 4 reads channels[3] + the latent of channels[3] widths);
    latent_hidden: the width of the μ and log σ² blocks; dropout: inside every block (training only)."""

    dct_n: int = positive(8)
    joints: int = non_negative(0)
    t_his: int = positive(15)
    t_pred: int = positive(60)
    channels: tuple[int, ...] = (128, 64, 128, 64, 128, 64, 128)
    latent_hidden: int = positive(32)
    dropout: float = fraction(0.1)

    def __post_init__(self):
        super().__post_init__()
        object.__setattr__(self, "channels", tuple(int(c) for c in self.channels))
        if len(self.channels) != 7 or min(self.channels) < 1:
            raise InputError(f"model.stars.channels must be 7 positive widths (blocks 0–6), got {list(self.channels)}")
        if self.dct_n > self.t_his + self.t_pred:
            raise InputError(
                f"model.stars.dct_n={self.dct_n} exceeds the {self.t_his + self.t_pred} frames (t_his + t_pred) "
                "the DCT runs over"
            )


def skeleton_mask(skeleton: Skeleton) -> torch.Tensor:
    """S (V, V) float32 over the position joints: ones on the diagonal, for a joint and its parent, and for a
    left joint and its mirror. Parents are the dataset's original ones: a skeleton of some joints of another
    preset (``subset_of``, Human3.6M's 17 of 32) reads that tree, so a joint whose parent was removed has none."""
    # protocol: docs/models/stars.md — STARS builds S from the 32-joint parents on Human3.6M (no shoulder edge)
    joints = skeleton.position_joints
    if skeleton.subset_of is not None:
        parents = get_skeleton(skeleton.subset_of).parents
        original = [skeleton.subset_joints[j] for j in joints]
    else:
        parents, original = skeleton.parents, list(joints)
    at = {joint: v for v, joint in enumerate(original)}
    mask = torch.eye(len(joints))
    for v, joint in enumerate(original):
        if parents[joint] in at:
            mask[v, at[parents[joint]]] = mask[at[parents[joint]], v] = 1.0
    mirror, position = skeleton.mirror_joints, {joint: v for v, joint in enumerate(joints)}
    for v, joint in enumerate(joints):
        if mirror[joint] in position:
            mask[v, position[mirror[joint]]] = 1.0  # symmetric: the mirror's own row sets the other half
    return mask


class _Graph(nn.Module):
    """The two learned mixings of a block: ``T (V, n, n)`` over the coefficients, ``A (n, V, V)`` over the joints."""

    def __init__(self, n: int, joints: int, *, mask: torch.Tensor | None, shared_a: nn.Parameter | None):
        super().__init__()
        if shared_a is None:
            shared_a = nn.Parameter(
                torch.empty(n, joints, joints).uniform_(-1 / math.sqrt(joints), 1 / math.sqrt(joints))
            )
        self.A = shared_a
        self.T = nn.Parameter(torch.empty(joints, n, n).uniform_(-1 / math.sqrt(n), 1 / math.sqrt(n)))
        self.register_buffer("mask", mask, persistent=False)  # built from the skeleton, never stored

    def forward(self, x: torch.Tensor) -> torch.Tensor:  # (M, C, n, V)
        x = torch.einsum("mckv,vkq->mcqv", x, self.T)  # each joint's coefficients mixed by its T[v]
        adjacency = self.A if self.mask is None else self.A * self.mask  # (n, V, V)
        return torch.einsum("mckv,kvw->mckw", x, adjacency)  # each coefficient's joints mixed by A[k]


class _Block(nn.Module):
    """``PReLU(Dropout(BN(Conv_(3,1)(graph(x)))) + residual(x))``; the submodule names are the released files'."""

    def __init__(self, c_in: int, c_out: int, *, n: int, joints: int, dropout: float, mask=None, shared_a=None):
        super().__init__()
        self.gcn = _Graph(n, joints, mask=mask, shared_a=shared_a)
        self.tcn = nn.Sequential(
            nn.Conv2d(c_in, c_out, kernel_size=(3, 1), padding=(1, 0)), nn.BatchNorm2d(c_out), Dropout(dropout)
        )
        self.residual = (
            nn.Identity()
            if c_in == c_out
            else nn.Sequential(nn.Conv2d(c_in, c_out, kernel_size=1), nn.BatchNorm2d(c_out))
        )
        self.prelu = nn.PReLU()

    def forward(self, x: torch.Tensor) -> torch.Tensor:  # (M, C_in, n, V) → (M, C_out, n, V)
        return self.prelu(self.tcn(self.gcn(x)) + self.residual(x))


def _anchor(*shape: int) -> nn.Parameter:
    return nn.Parameter(torch.empty(*shape).uniform_(-1.0, 1.0))


#: the skeleton of a released file → the preset of its run (``posecast import stars``)
_RELEASE_PRESETS = {"humaneva15": "humaneva/stars", "h36m17": "h36m-pos/stars"}


def _release_preset(state: dict, *, source: str) -> str:
    return _RELEASE_PRESETS[released_config(state, where=source).skeleton]


def _import_released(model: STARS, state: dict, *, source: str, what: str) -> dict:
    release = released_config(state, where=source)
    load_released(model, state, where=source)
    return {"release": release.skeleton, "dct_n": release.options.dct_n}


@register_model(
    "stars",
    options=STARSConfig,
    representations=("xyz",),
    tiny={"dct_n": 3, "t_his": 4, "t_pred": 5, "channels": [4, 3, 4, 3, 6, 3, 4], "latent_hidden": 2},
    importer=Importer(
        preset="humaneva/stars",
        what="STARS weights",
        load=_import_released,
        read=lambda path: read_released(path),  # defined below, with the other readers of the released files
        preset_of=_release_preset,
    ),
)
class STARS(MotionModel):
    """The STARS prediction network on root-relative joint positions in metres (no normalisation)."""

    stochastic: ClassVar[bool] = True

    def __init__(self, options: STARSConfig, *, head: HeadSpec | None = None, skeleton: Skeleton, rep: str):
        super().__init__(skeleton=skeleton, rep=rep)  # STARS has no output head: block 7 gives the coordinates
        if options.joints and options.joints != self.num_joints:
            raise InputError(
                f"model.stars.joints={options.joints}, but skeleton {skeleton.name!r} has {self.num_joints} "
                "position joints"
            )
        self.t_his, self.t_pred, self.dct_n = options.t_his, options.t_pred, options.dct_n
        n, joints, widths = options.dct_n, self.num_joints, options.channels
        mask = skeleton_mask(skeleton)
        ins = (3, widths[0], widths[1], widths[2], 2 * widths[3], widths[4], widths[5], widths[6])
        outs = (*widths[:4], widths[4], widths[5], widths[6], 3)
        self.st_gcnns = nn.ModuleList()
        for i, (c_in, c_out) in enumerate(zip(ins, outs)):
            shared = self.st_gcnns[_SHARED_A[i]].gcn.A if i in _SHARED_A else None
            block_mask = mask if i in _MASKED else None
            self.st_gcnns.append(
                _Block(c_in, c_out, n=n, joints=joints, dropout=options.dropout, mask=block_mask, shared_a=shared)
            )
        hidden = options.latent_hidden
        block = dict(n=n, joints=joints, dropout=options.dropout)
        self.e_mu_1, self.e_logvar_1 = _Block(widths[3], hidden, **block), _Block(widths[3], hidden, **block)
        self.e_mu_2, self.e_logvar_2 = nn.Linear(hidden, widths[3]), nn.Linear(hidden, widths[3])
        self.T1 = _anchor(TEMPORAL_ANCHORS, 1, widths[2], n, 1)
        self.A1 = _anchor(SPATIAL_ANCHORS, 1, widths[2], 1, joints)
        self.T2 = _anchor(SPATIAL_ANCHORS, 1, widths[4], n, 1)
        self.A2 = _anchor(TEMPORAL_ANCHORS, 1, widths[4], 1, joints)
        frames = options.t_his + options.t_pred
        dct = dct_matrix(frames)[:n]  # (n, L)
        self.register_buffer("dct", dct.float(), persistent=False)
        self.register_buffer("idct", dct.T.contiguous().float(), persistent=False)  # (L, n): D⁻¹ = Dᵀ, first n columns
        pad = list(range(options.t_his)) + [options.t_his - 1] * options.t_pred
        self.register_buffer("pad", torch.tensor(pad), persistent=False)

    @classmethod
    def check_config(cls, options, *, seed_frames: int) -> None:
        raise InputError(_NOT_TRAINED)

    def forward(self, seed: torch.Tensor, target: torch.Tensor) -> ModelOutput:
        raise InputError(_NOT_TRAINED)

    def predict(self, seed: torch.Tensor, num_frames: int) -> torch.Tensor:
        """The first future (anchors a = b = 0) with ε = 0: (B, num_frames, 3V), deterministic."""
        self._check_sampling(seed, num_frames, 1)
        return self._futures(seed, None)[:, 0, :num_frames]

    @property
    def max_samples(self) -> int:
        return STARS_SAMPLES  # the anchor pairs

    def sample(
        self, seed: torch.Tensor, num_frames: int, num_samples: int, *, generator: torch.Generator | None = None
    ) -> torch.Tensor:
        """seed (B, ≥t_his, 3V) → (B, K, num_frames, 3V): the first K = num_samples ≤ 50 futures in STARS's order
        (m = 5b + a), all from one pass of the B·50 rows; ε (50B, channels[3], n, V) drawn from ``generator``."""
        self._check_sampling(seed, num_frames, num_samples)
        width = self.e_mu_2.out_features
        shape = (STARS_SAMPLES * seed.shape[0], width, self.dct_n, self.num_joints)
        eps = standard_normal(shape, like=seed, generator=generator)  # a CPU generator may drive a GPU model
        return self._futures(seed, eps)[:, :num_samples, :num_frames]

    def _check_sampling(self, seed: torch.Tensor, num_frames: int, num_samples: int) -> None:
        self._check(seed)
        if seed.shape[1] < self.t_his:
            raise InputError(f"STARS reads the last {self.t_his} seed frames, got a seed of {seed.shape[1]}")
        if not 1 <= num_frames <= self.t_pred:
            raise InputError(f"STARS predicts 1..{self.t_pred} frames (one pass, no roll-out), asked for {num_frames}")
        if not 1 <= num_samples <= STARS_SAMPLES:
            raise InputError(
                f"STARS draws 1..{STARS_SAMPLES} futures a window (its anchor pairs), asked for {num_samples}"
            )

    def _futures(self, seed: torch.Tensor, eps: torch.Tensor | None) -> torch.Tensor:
        """All 50 futures (B, 50, t_pred, 3V); ε None: z = μ. In evaluation mode the same network runs on
        channels-last tensors with the batch norms folded in (:func:`_fused_futures`, about 3× less CPU time)."""
        if not self.training:
            return _fused_futures(self, seed, eps)
        return self._module_futures(seed, eps)

    def _module_futures(self, seed: torch.Tensor, eps: torch.Tensor | None) -> torch.Tensor:
        """All 50 futures through the modules as the released code lays them out, (M, C, n, V)."""
        batch, joints, n = seed.shape[0], self.num_joints, self.dct_n
        window = seed[:, -self.t_his :].index_select(1, self.pad)  # (B, L, 3V), the last seed frame repeated
        frames = window.shape[1]
        channels = window.reshape(batch, frames, joints, 3).transpose(2, 3).reshape(batch, frames, 3 * joints)
        res = torch.matmul(self.dct, channels).reshape(batch, n, 3, joints).permute(0, 2, 1, 3)  # (B, 3, n, V)
        h = res
        for block in self.st_gcnns[:3]:
            h = block(h)  # (B, C2, n, V)
        # level 1: sample m1 = 10a + b of temporal anchor a and spatial anchor b, sample-major rows m1·B + i
        h = h[None, None] + self.T1[:, None] + self.A1[None]  # (5, 10, B, C2, n, V)
        u = self.st_gcnns[3](h.reshape(STARS_SAMPLES * batch, *h.shape[3:]))  # (50B, C3, n, V)
        mu = self.e_mu_2(self.e_mu_1(u).mean(dim=(2, 3)))[..., None, None]  # (50B, C3, 1, 1)
        if eps is None:
            z = mu.expand_as(u)
        else:
            logvar = self.e_logvar_2(self.e_logvar_1(u).mean(dim=(2, 3)))[..., None, None]
            z = mu + eps * torch.exp(0.5 * logvar)  # (50B, C3, n, V)
        g = self.st_gcnns[4](torch.cat([u, z], dim=1))  # (50B, C4, n, V)
        # level 2: output m2 = 5b + a reads level-1 sample 10a + b and adds T2[b] + A2[a]
        g = g.reshape(TEMPORAL_ANCHORS, SPATIAL_ANCHORS, batch, *g.shape[1:]).transpose(0, 1)  # (10, 5, B, C4, n, V)
        g = g + self.T2[:, None] + self.A2[None]
        out = g.reshape(STARS_SAMPLES * batch, *g.shape[3:])
        for block in self.st_gcnns[5:]:
            out = block(out)  # (50B, 3, n, V)
        out = out.reshape(STARS_SAMPLES, batch, 3, n, joints) + res  # the DCT of the padded seed added back
        coefficients = out.permute(0, 1, 3, 2, 4).reshape(STARS_SAMPLES, batch, n, 3 * joints)
        frames_out = torch.matmul(self.idct, coefficients)  # (50, B, L, 3V) coordinate-major
        joint_major = frames_out.reshape(STARS_SAMPLES, batch, frames, 3, joints).transpose(3, 4)
        return joint_major.reshape(STARS_SAMPLES, batch, frames, 3 * joints).transpose(0, 1)[:, :, self.t_his :]


# --------------------------------------------------------------------------- evaluation, channels last


def _folded(conv: nn.Conv2d, norm: nn.BatchNorm2d) -> tuple[torch.Tensor, torch.Tensor]:
    """A convolution followed by an evaluation-mode batch norm as one: weights (C_out, C_in, kh, kw), bias (C_out,)."""
    scale = norm.weight / torch.sqrt(norm.running_var + norm.eps)
    bias = conv.bias if conv.bias is not None else torch.zeros_like(norm.running_mean)
    return conv.weight * scale[:, None, None, None], (bias - norm.running_mean) * scale + norm.bias


def _fused_block(block: _Block, x: torch.Tensor) -> torch.Tensor:
    """A block on channels-last x (n, V, M, C_in) → (n, V, M, C_out): the graph mixings as two batched products
    (per joint over the coefficients by T[v], per coefficient over the joints by A[k]); the (3, 1) convolution and
    its batch norm folded, three products accumulated in place, one a tap, each reading the coefficients shifted by
    one; the residual's 1×1 convolution likewise (no temporary larger than the output: fresh pages cost more than
    the arithmetic)."""
    n, joints, rows, c_in = x.shape
    graph = block.gcn
    adjacency = graph.A if graph.mask is None else graph.A * graph.mask  # (n, V, V)
    by_joint = x.transpose(0, 1).reshape(joints, n, rows * c_in)  # (V, n, M·C)
    mixed = torch.bmm(graph.T.transpose(1, 2), by_joint)  # (V, n, M·C): Σ_k T[v, k, q] x[k, v]
    mixed = mixed.view(joints, n, rows * c_in).transpose(0, 1)  # (n, V, M·C)
    mixed = torch.bmm(adjacency.transpose(1, 2), mixed)  # (n, V, M·C): Σ_v A[k, v, w] x[k, v]
    weight, bias = _folded(block.tcn[0], block.tcn[1])  # (C_out, C_in, 3, 1): taps k − 1, k, k + 1
    c_out = weight.shape[0]
    taps = weight[..., 0].permute(2, 1, 0)  # (3, C_in, C_out)
    identity = isinstance(block.residual, nn.Identity)
    if not identity:
        r_weight, r_bias = _folded(block.residual[0], block.residual[1])
        bias = bias + r_bias
    mixed = mixed.view(n, joints * rows, c_in)
    out = torch.addmm(bias, mixed.view(-1, c_in), taps[1]).view(n, joints * rows, c_out)
    # coefficient k reads k − 1 through tap 0 and k + 1 through tap 2 (zero padding at the ends)
    out[1:].view(-1, c_out).addmm_(mixed[:-1].reshape(-1, c_in), taps[0])
    out[:-1].view(-1, c_out).addmm_(mixed[1:].reshape(-1, c_in), taps[2])
    if identity:
        out += x.view(n, joints * rows, c_in)
    else:
        out.view(-1, c_out).addmm_(x.reshape(-1, c_in), r_weight[:, :, 0, 0].T)
    return F.prelu(out, block.prelu.weight).view(n, joints, rows, c_out)


def _anchors(temporal: torch.Tensor, spatial: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """Anchors (A, 1, C, n, 1) and (B, 1, C, 1, V) → channels last (n, A, C) and (V, B, C)."""
    return temporal[:, 0, :, :, 0].permute(2, 0, 1), spatial[:, 0, :, 0, :].permute(2, 0, 1)


@torch.no_grad()
def _fused_futures(model: STARS, seed: torch.Tensor, eps: torch.Tensor | None) -> torch.Tensor:
    """:meth:`STARS._module_futures` in evaluation mode on channels-last tensors (n, V, M, C), M the rows (sample
    m, window i) in the same order m·B + i: the same numbers to float32 rounding."""
    batch, joints, n = seed.shape[0], model.num_joints, model.dct_n
    window = seed[:, -model.t_his :].index_select(1, model.pad)  # (B, L, 3V), the last seed frame repeated
    res = torch.einsum("kl,blvc->kvbc", model.dct, window.view(batch, -1, joints, 3))  # (n, V, B, 3)
    h = res
    for block in model.st_gcnns[:3]:
        h = _fused_block(block, h)  # (n, V, B, C2)
    t1, a1 = _anchors(model.T1, model.A1)  # (n, 5, C2), (V, 10, C2)
    # level 1: sample m1 = 10a + b of temporal anchor a and spatial anchor b: rows (10a + b)·B + i
    h = h[:, :, None, None] + t1[:, None, :, None, None] + a1[None, :, None, :, None]  # (n, V, 5, 10, B, C2)
    u = _fused_block(model.st_gcnns[3], h.reshape(n, joints, STARS_SAMPLES * batch, -1))  # (n, V, 50B, C3)
    mu = model.e_mu_2(_fused_block(model.e_mu_1, u).mean(dim=(0, 1)))  # (50B, C3)
    if eps is None:
        z = mu.expand_as(u)
    else:
        logvar = model.e_logvar_2(_fused_block(model.e_logvar_1, u).mean(dim=(0, 1)))
        z = mu + eps.permute(2, 3, 0, 1) * torch.exp(0.5 * logvar)  # ε (50B, C3, n, V) as drawn, channels last
    g = _fused_block(model.st_gcnns[4], torch.cat([u, z], dim=-1))  # (n, V, 50B, C4)
    # level 2: output m2 = 5b + a reads level-1 sample 10a + b and adds T2[b] + A2[a]
    g = g.view(n, joints, TEMPORAL_ANCHORS, SPATIAL_ANCHORS, batch, -1).transpose(2, 3)  # (n, V, 10, 5, B, C4)
    t2, a2 = _anchors(model.T2, model.A2)  # (n, 10, C4), (V, 5, C4)
    g = g + t2[:, None, :, None, None] + a2[None, :, None, :, None]
    out = g.reshape(n, joints, STARS_SAMPLES * batch, -1)
    for block in model.st_gcnns[5:]:
        out = _fused_block(block, out)  # (n, V, 50B, 3)
    out = out.view(n, joints, STARS_SAMPLES, batch, 3) + res[:, :, None]  # the DCT of the padded seed added back
    frames = model.idct[model.t_his :] @ out.view(n, -1)  # (t_pred, V·50·B·3): the predicted frames only
    frames = frames.view(-1, joints, STARS_SAMPLES, batch, 3).permute(3, 2, 0, 1, 4)  # (B, 50, t_pred, V, 3)
    return frames.reshape(batch, STARS_SAMPLES, -1, 3 * joints)


# --------------------------------------------------------------------------- the released weights


class ReleasedSTARS(NamedTuple):
    """What a released file is: the options of its network and the skeleton of its dataset."""

    options: STARSConfig
    skeleton: str


#: (n, V) of the released files → (skeleton, t_his, t_pred) of their dataset
_RELEASED = {(8, 14): ("humaneva15", 15, 60), (20, 16): ("h36m17", 25, 100)}


def _load_inner_file(data: bytes):
    """A tensor storage the pickle holds as a nested legacy torch file, read with ``weights_only``."""
    return torch.load(io.BytesIO(data), weights_only=True)


def read_released(path: str | Path) -> dict[str, torch.Tensor]:
    """The ``model_dict`` of a released STARS file (``{'model_dict': OrderedDict, 'meta': …}``, a plain pickle).

    Read with a restricted unpickler: ``collections.OrderedDict`` and ``torch._utils._rebuild_tensor_v2``, and
    ``torch.storage._load_from_bytes`` mapped to ``torch.load(…, weights_only=True)`` of the inner bytes; any
    other global is an :class:`InputError` naming the file, raised before anything runs.
    """
    allowed = {
        ("collections", "OrderedDict"): collections.OrderedDict,
        ("torch._utils", "_rebuild_tensor_v2"): torch._utils._rebuild_tensor_v2,
        ("torch.storage", "_load_from_bytes"): _load_inner_file,
    }
    found = load_restricted_pickle(path, allowed=allowed, what="a tensor of a STARS state dict")
    state = found.get("model_dict") if isinstance(found, dict) else None
    if not isinstance(state, dict) or not all(isinstance(v, torch.Tensor) for v in state.values()):
        raise InputError(f"{path}: not a released STARS file (no 'model_dict' of tensors)")
    return dict(state)


def _state(source: str | Path | dict) -> tuple[dict[str, torch.Tensor], str]:
    return (source, "state dict") if isinstance(source, dict) else (read_released(source), str(source))


def released_config(source: str | Path | dict, *, where: str | None = None) -> ReleasedSTARS:
    """The options and skeleton of a released file (or its state dict), from the shapes of its anchors:
    n = ``T1.shape[3]``, V = ``A1.shape[4]`` (HumanEva-I 8 and 14, Human3.6M 20 and 16); ``where``: the file the
    messages name (a state dict's source)."""
    state, found = _state(source)
    where = where or found
    if "T1" not in state or "A1" not in state or state["T1"].dim() != 5 or state["A1"].dim() != 5:
        raise InputError(f"{where}: not a STARS state dict (no anchors T1, A1 of 5 dimensions)")
    key = (int(state["T1"].shape[3]), int(state["A1"].shape[4]))
    if key not in _RELEASED:
        raise InputError(f"{where}: n = {key[0]} coefficients and V = {key[1]} joints match no released STARS network")
    skeleton, t_his, t_pred = _RELEASED[key]
    return ReleasedSTARS(STARSConfig(dct_n=key[0], joints=key[1], t_his=t_his, t_pred=t_pred), skeleton)


def load_released(model: STARS, source: str | Path | dict, *, where: str | None = None) -> None:
    """Load a released file (or its state dict) into ``model``: every key and shape checked, and the stored copies
    of the shared ``gcn.A`` tensors checked equal (a file whose copies differ is refused). ``where``: the file
    the messages name (a state dict's source)."""
    state, found = _state(source)
    where = where or found
    for block, owner in _SHARED_A.items():
        copy, original = f"st_gcnns.{block}.gcn.A", f"st_gcnns.{owner}.gcn.A"
        if copy in state and original in state and not torch.equal(state[copy], state[original]):
            raise InputError(f"{where}: {copy} differs from {original}; the network shares one tensor there")
    load_checked(model, state, source=where, what="a STARS state dict of this network")
