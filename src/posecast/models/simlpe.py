"""siMLPe (Guo et al., *Back to MLP: A Simple Baseline for Human Motion Prediction*, WACV 2023; docs/models/simlpe.md).

One roll-out maps the last S = 50 frames of the flat pose vector (H3.6M: the 22 position joints in
metres, 66 values) to the next 10:

    seed (B, S, C) ─DCT─► coefficients (B, S, C) ─fc_in─► ─48 × [h ← h + LN(FC_t(h))]─► ─fc_out─►
        ─IDCT, first 10 rows─► offsets (B, 10, C) ─+ last seed frame─► (B, 10, C)

- DCT: the orthonormal DCT-II over time, ``D[k, i] = w_k cos(π (i + ½) k / S)`` (``w_0 = √(1/S)``,
  else ``√(2/S)``); the inverse is ``Dᵀ``.
- ``fc_in``, ``fc_out``: ``Linear(C, C)`` on each coefficient row (over the channels).
- A block: ``FC_t`` = ``Linear(S, S)`` along the coefficient axis, then a layer norm over the C
  channels of each coefficient row (ε 1e-5, learned scale and shift of shape C), added to its input.
- No residual around the whole stack: an early ``model.py`` of siMLPe added the stack's input to
  its output once more (``h₀ + blocks(h₀)``); the released code (``motion_mlp``) does not, nor does the paper,
  and only without it do the released weights give siMLPe's published errors (h36m-3d-256, 80 ms:
  walking 9.7 mm, not 14.5; benchmarks/RESULTS.md).
- Initialisation: ``FC_t`` and ``fc_out`` Xavier-uniform with gain 1e-8, zero bias, so the network
  starts as "repeat the last seed frame"; ``fc_in`` keeps PyTorch's default. 137,580 parameters on H3.6M.
- More than 10 frames: roll-outs of 10, each appending its frames to the window and dropping the
  oldest (25 frames = 3 roll-outs, the last cut to 5). ``forward`` runs the roll-outs the target
  needs on the model's own outputs (training on 10 target frames is siMLPe's single roll-out).

The network works on any flat vector (any skeleton, joint count and representation); its sizes
follow ``feature_size``.

**The SPL variant** (``head: spl``, with ``simlpe: {head_on: frames}`` in ``h36m3d/simlpe-spl``). The
output layer ``fc_out`` is replaced by the structured prediction layer of Aksan et al. (one
``Linear(H)-ReLU-Linear(3)`` a joint, reading the context and its parent's prediction, joints in
kinematic-chain order; the tree of the position joints is ``Skeleton.modelled_parents("xyz")``: a
joint's parent is its nearest predicted ancestor). It runs on the *decoded frames*: the stack's
output is first taken back to time by the IDCT (``(B, 10, C)``, one context vector a future frame),
then the SPL predicts each joint's offset from the last seed frame, frame by frame. Why there: the
SPL's idea is that a joint's pose depends on its parent's *pose*, which exists per frame; a DCT
coefficient row is one frequency of the whole window, and a per-joint ReLU on it has no kinematic
meaning. Moving ``fc_out`` behind the IDCT changes nothing else: a linear layer commutes with the
IDCT (up to how its bias is spread over the frames), so ``simlpe`` and ``simlpe-spl`` differ in the
structure of the output layer only. The SPL's output weights start 1e-8 times their default (zero
bias), so siMLPe-SPL also starts as the identity. ``head_on: coefficients`` puts any head
(the SPL included) where ``fc_out`` is, on the coefficient rows.

``released_state_dict`` maps the authors' released ``state_dict`` (either key naming) onto this
module's keys.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from enum import StrEnum

import torch
from torch import nn

from posecast.errors import InputError
from posecast.models.base import ModelOutput, MotionModel
from posecast.models.dct import dct_matrix
from posecast.models.heads import HeadSpec, SPLHead, build_head
from posecast.models.options import Options, non_negative, positive
from posecast.models.registry import Importer, register_model
from posecast.models.simlpe_stack import block_stack
from posecast.skeleton import Skeleton

__all__ = ["SiMLPe", "SiMLPeConfig", "SiMLPeHeadOn", "released_state_dict", "load_released"]


class SiMLPeHeadOn(StrEnum):
    coefficients = "coefficients"  # each DCT coefficient row (siMLPe's fc_out)
    frames = "frames"  # each decoded future frame (siMLPe-SPL)


@dataclass(frozen=True)
class SiMLPeConfig(Options):
    """frames: input frames (the DCT length); blocks: MLP blocks; out: frames a roll-out predicts
    (siMLPe's: 50, 48, 10); head_on: where the output layer runs."""

    frames: int = positive(50)
    blocks: int = non_negative(48)
    out: int = positive(10)
    head_on: SiMLPeHeadOn = SiMLPeHeadOn.coefficients

    def __post_init__(self):
        super().__post_init__()
        if self.out > self.frames:
            raise InputError(
                f"model.simlpe.out={self.out} frames cannot exceed the "
                f"model.simlpe.frames={self.frames} a roll-out decodes"
            )


_PIECE = 64  # windows a piece of predict without autograd
_SAME_SIZE_INT = {2: torch.int16, 4: torch.int32, 8: torch.int64}  # a float's bits, compared exactly
_INIT_GAIN = 1e-8  # siMLPe's Xavier gain for the temporal FCs and fc_out: the network starts as the identity


class Block(nn.Module):
    """``h ← h + LN(FC_t(h))`` on ``(S, B, C)``: the FC mixes the S coefficients, the norm the C channels.

    Coefficient-major layout: ``FC_t`` is one GEMM ``(S, S) @ (S, B·C)`` and the norm runs over the
    contiguous last axis, so neither needs a transposed copy (faster on a CPU than siMLPe's
    ``(B, C, S)``; the same numbers, tests/models/test_simlpe.py).
    """

    def __init__(self, frames: int, channels: int):
        super().__init__()
        self.fc = nn.Linear(frames, frames)
        self.norm = nn.LayerNorm(channels, eps=1e-5)
        nn.init.xavier_uniform_(self.fc.weight, gain=_INIT_GAIN)
        nn.init.zeros_(self.fc.bias)

    def forward(self, h: torch.Tensor) -> torch.Tensor:
        s, b, c = h.shape
        y = torch.addmm(self.fc.bias.unsqueeze(1), self.fc.weight, h.reshape(s, b * c)).view(s, b, c)  # (S, B, C)
        return h + self.norm(y)  # the norm over the C channels of each coefficient row


def _block_tensors(blocks: nn.ModuleList) -> list[tuple]:
    """Each block's ``(W, b as a column, γ, β, ε)``, fetched once for a series of roll-outs."""
    return [(b.fc.weight, b.fc.bias.unsqueeze(1), b.norm.weight, b.norm.bias, b.norm.eps) for b in blocks]


def _blocks_in_place(h: torch.Tensor, blocks: list[tuple]) -> torch.Tensor:
    """Every :meth:`Block.forward` in turn without autograd, updating ``h`` (S, B, C) in place with one scratch
    tensor. The same operations (``addmm``, the layer norm's kernel, an add), so the same values; the blocks'
    tensors come from :func:`_block_tensors`, so no module call or attribute lookup runs per block (4–8% of the
    inference's CPU at 64 windows a piece)."""
    s, b, c = h.shape
    y = torch.empty_like(h)
    flat_h, flat_y = h.view(s, b * c), y.view(s, b * c)
    for weight, bias, gamma, beta, eps in blocks:
        torch.addmm(bias, weight, flat_h, out=flat_y)  # (S, B·C)
        h.add_(torch.layer_norm(y, (c,), gamma, beta, eps))
    return h


@register_model(
    "simlpe",
    options=SiMLPeConfig,
    tiny={"frames": 4, "blocks": 2, "out": 2},  # a 4-frame window, roll-outs of 2
    importer=Importer(
        preset="h36m3d/simlpe",
        what="siMLPe state dict",
        load=lambda model, state, *, source, what: load_released(model, state, source=source),
    ),
)
class SiMLPe(MotionModel):
    def __init__(self, options: SiMLPeConfig, *, head: HeadSpec, skeleton: Skeleton, rep: str):
        super().__init__(skeleton=skeleton, rep=rep, head=head)
        frames, channels = options.frames, self.feature_size
        self.frames, self.out_frames, self.head_on = frames, options.out, options.head_on
        if rep == "xyz":
            self.default_loss = "position_velocity"  # siMLPe's objective (docs/models/simlpe.md#presets)
        dct = dct_matrix(frames)
        self.register_buffer("dct", dct.float(), persistent=False)  # (S, S)
        self.register_buffer("idct", dct.T[: options.out].contiguous().float(), persistent=False)  # (O, S)
        self.fc_in = nn.Linear(channels, channels)
        self.blocks = nn.ModuleList(Block(frames, channels) for _ in range(options.blocks))
        self.head = build_head(head, context_size=channels, skeleton=skeleton, rep=rep)
        self._start_as_identity()

    def inert_parameters(self) -> frozenset[str]:
        # FC_t's bias adds b[s] to every channel of coefficient row s; the norm subtracts each row's channel mean
        return frozenset(f"blocks.{i}.fc.bias" for i in range(len(self.blocks)))

    @classmethod
    def check_config(cls, options: SiMLPeConfig, *, seed_frames: int) -> None:
        if seed_frames < options.frames:
            raise InputError(
                f"data.seed_frames={seed_frames}: siMLPe reads the last model.simlpe.frames={options.frames} "
                f"seed frames; give data.seed_frames >= {options.frames} (or a smaller model.simlpe.frames)"
            )

    def _start_as_identity(self) -> None:
        with torch.no_grad():
            if isinstance(self.head, SPLHead):
                self.head.output_weight.mul_(_INIT_GAIN)
                self.head.output_bias.zero_()
            else:  # LinearHead / DenseHead: the last Linear is ``out`` (siMLPe's fc_out)
                nn.init.xavier_uniform_(self.head.out.weight, gain=_INIT_GAIN)
                nn.init.zeros_(self.head.out.bias)

    def _rollout(self, window: torch.Tensor, blocks: list[tuple] | None = None) -> torch.Tensor:
        """The last S frames ``(B, S, C)`` → the next ``out_frames`` frames ``(B, O, C)``; ``blocks``: the blocks'
        tensors for inference (:func:`_block_tensors`, fetched here if not given)."""
        batch, frames, channels = window.shape
        x = torch.mm(self.dct, window.transpose(0, 1).reshape(frames, -1))  # (S, B·C): DCT over time
        h = self.fc_in(x.view(frames, batch, channels))  # (S, B, C): fc_in on each coefficient row
        if torch.is_grad_enabled():  # training: one autograd node, in pieces of windows (simlpe_stack.py)
            h = block_stack(h, self.blocks)
        else:  # inference: the blocks update h in place (fc_in's output is ours)
            _blocks_in_place(h, _block_tensors(self.blocks) if blocks is None else blocks)
        if self.head_on == SiMLPeHeadOn.frames:
            context = torch.mm(self.idct, h.view(frames, -1)).view(-1, batch, channels)  # (O, B, C) decoded
            offsets = self.head(context.transpose(0, 1))  # (B, O, C): one context a future frame
        else:
            out = self.head(h)  # (S, B, C): fc_out on each coefficient row
            offsets = torch.mm(self.idct, out.reshape(frames, -1)).view(-1, batch, out.shape[-1]).transpose(0, 1)
        return window[:, -1:] + offsets  # (B, O, C): residual on the last input frame

    def _rollouts(self, seed: torch.Tensor, num_frames: int) -> torch.Tensor:
        if seed.shape[1] < self.frames:
            raise InputError(f"siMLPe reads the last {self.frames} seed frames, got a seed of {seed.shape[1]}")
        window, outs, done = seed[:, -self.frames :], [], 0
        blocks = None if torch.is_grad_enabled() else _block_tensors(self.blocks)
        while done < num_frames:
            out = self._rollout(window, blocks)  # (B, O, C)
            outs.append(out)
            done += out.shape[1]
            window = torch.cat([window[:, out.shape[1] :], out], dim=1)  # append, drop the oldest
        return torch.cat(outs, dim=1)[:, :num_frames]

    def forward(self, seed: torch.Tensor, target: torch.Tensor) -> ModelOutput:
        self._check(seed, target)
        return ModelOutput(self._rollouts(seed, target.shape[1]), target, seed.new_zeros(()))

    def predict(self, seed: torch.Tensor, num_frames: int) -> torch.Tensor:
        self._check(seed)
        if torch.is_grad_enabled():
            return self._rollouts(seed, num_frames)
        # A window's values do not depend on the others in its batch (tests/models/test_simlpe.py), so equal
        # windows get equal predictions: each distinct one is predicted once (h36m-3d-256 draws 2,816
        # windows, 2,683 of them distinct), compared bit for bit (-0.0 is not 0.0 here).
        window = seed[:, -self.frames :]
        bits = window.reshape(len(window), -1).view(_SAME_SIZE_INT[window.element_size()])  # (B, S·C)
        distinct, back = torch.unique(bits, dim=0, return_inverse=True)
        if len(distinct) < len(window):
            return self._pieces(distinct.view(window.dtype).view(-1, *window.shape[1:]), num_frames)[back]
        return self._pieces(window, num_frames)

    def _pieces(self, window: torch.Tensor, num_frames: int) -> torch.Tensor:
        # Pieces of windows whose activations (S × B × C floats: 50 × 64 × 66 = 845 KB) stay in a core's
        # cache through the 48 blocks: 25% less CPU than batches of 256.
        return torch.cat([self._rollouts(piece, num_frames) for piece in window.split(_PIECE)])


# --- the released weights ----------------------------------------------------------------------

# (released key pattern, our key); a block's index is group 1. Both namings of the authors' code:
# ``motion_transformer.transformer.N`` (the released h36m_model_40000.pth) and ``motion_mlp.mlps.N``.
_RELEASED_KEYS = (
    (r"motion_fc_in\.(weight|bias)", "fc_in.{0}"),
    (r"motion_fc_out\.(weight|bias)", "head.out.{0}"),
    (r"motion_(?:transformer\.transformer|mlp\.mlps)\.(\d+)\.fc0\.fc\.(weight|bias)", "blocks.{0}.fc.{1}"),
    (r"motion_(?:transformer\.transformer|mlp\.mlps)\.(\d+)\.norm0\.alpha", "blocks.{0}.norm.weight"),
    (r"motion_(?:transformer\.transformer|mlp\.mlps)\.(\d+)\.norm0\.beta", "blocks.{0}.norm.bias"),
)


def released_state_dict(state: dict, *, source: str = "state dict") -> dict[str, torch.Tensor]:
    """The authors' siMLPe ``state_dict`` → this module's (the plain ``head: linear`` model).

    The norms' ``alpha``/``beta`` of shape ``(1, C, 1)`` become ``(C,)``. An unknown key, or a key
    the model needs that is missing, is an :class:`InputError` naming ``source``; shapes are
    checked by ``load_state_dict``.
    """
    if not isinstance(state, dict) or not all(isinstance(v, torch.Tensor) for v in state.values()):
        raise InputError(f"{source}: not a siMLPe state dict (a mapping of parameter names to tensors)")
    out: dict[str, torch.Tensor] = {}
    unknown = []
    for key, value in state.items():
        key = key.removeprefix("module.")  # saved from a DataParallel wrapper
        for pattern, template in _RELEASED_KEYS:
            match = re.fullmatch(pattern, key)
            if match:
                name = template.format(*match.groups())
                out[name] = value.reshape(-1) if name.endswith(("norm.weight", "norm.bias")) else value
                break
        else:
            unknown.append(key)
    if unknown:
        raise InputError(
            f"{source}: not a siMLPe state dict (unknown keys {unknown[:3]}{' …' if len(unknown) > 3 else ''})"
        )
    return out


def load_released(model: SiMLPe, state: dict, *, source: str = "state dict") -> None:
    """Load the authors' weights into ``model`` (built with the released sizes); any mismatch is an InputError."""
    mapped = released_state_dict(state, source=source)
    missing = sorted(set(model.state_dict()) - set(mapped))
    if missing:
        raise InputError(
            f"{source}: incomplete siMLPe state dict ({len(missing)} tensors missing, e.g. {missing[0]!r})"
        )
    extra = sorted(set(mapped) - set(model.state_dict()))
    if extra:
        raise InputError(
            f"{source}: the state dict has {len(extra)} more tensors than a siMLPe of "
            f"{len(model.blocks)} blocks (e.g. {extra[0]!r})"
        )
    for name, tensor in model.state_dict().items():
        if mapped[name].shape != tensor.shape:
            raise InputError(
                f"{source}: {name} has shape {tuple(mapped[name].shape)}, a siMLPe for "
                f"{model.feature_size} values and {model.frames} frames needs {tuple(tensor.shape)}"
            )
    model.load_state_dict(mapped)
