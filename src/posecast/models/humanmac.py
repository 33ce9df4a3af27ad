"""HumanMAC (Chen et al., *HumanMAC: Masked Motion Completion for Human Motion Prediction*, ICCV 2023;
docs/models/humanmac.md): diffusion over the DCT coefficients of a whole window, predicting by masked
completion, on root-relative joint positions (``xyz``, metres, D = 3·V values a frame).

- Representation. The window (observation + future, T frames) through the orthonormal DCT-II over time
  (``models.dct.dct_matrix``, posecast's one DCT), first n coefficients kept: x₀ ``(n, D)``, one token per
  coefficient. The condition c: the observation padded with its last frame to T frames, same DCT.
- Denoiser. Tokens → Linear(D→W) + a learned position table (n × W, N(0, 1)); the timestep embedding
  (sinusoidal W, [cos, sin], frequencies exp(−ln 10⁴ · i/(W/2))) → Linear-SiLU-Linear; the condition enters
  only as Linear(n·D → W)(flattened c) added to it. L blocks, each self-attention (one LayerNorm, q/k/v
  without bias, softmax, dropout on the weights, no output projection) then an FFN (Linear W→F, GELU,
  dropout, Linear F→W zero-initialised); each residual branch through a stylization block ((scale, shift) =
  Linear(SiLU(emb)), y ← LN(y)(1 + scale) + shift, SiLU, dropout, Linear zero-initialised). Long skips:
  block i's input is added to block L−1−i's output for the second half (L even). The output layer (the
  ``linear`` head, Linear(W→D)) is zero-initialised. Authors': W 512, F 1024, 8 heads, dropout 0.2, L 4
  (HumanEva-I, n 10: 14,451,754 parameters) or 8 (Human3.6M, n 20: 28,401,712).
- Training (``forward``): t uniform in [1, S − 1], ε ~ N(0, I), x_t = √ᾱ_t x₀ + √(1 − ᾱ_t) ε, loss
  MSE(ε̂, ε) (``target: noise``, the authors') or MSE(x̂₀, x₀) (``target: x0``); the condition dropped for
  the whole batch with probability 1 − ``mod_train``; in training mode, once per batch, with p 0.5 each: a
  rotation about the vertical axis by θ ~ U(0, 2π), the first horizontal axis negated, the second negated
  (no left/right relabelling). All drawn from torch's RNG, so a seeded run repeats.
- Sampling (``sample``): DDIM with η = 0 over ``ddim_steps`` levels of the S-step cosine schedule
  (``models/diffusion.py``; 100 of 1,000: 991, 981, …, 1 → 0), no clipping; after **every** step the masked
  completion: c noised to the new level with fresh noise, both it and x taken to time through the inverse
  DCT's first n columns, the observed frames kept from the noised c and the future from x, back to n
  coefficients. The prediction is the inverse DCT of the final x; its future frames are returned. One coin a
  sample index drops the condition with probability 1 − ``mod_test`` for every seed of the call (the authors
  toss one a pass over the test set; per window the K coins are i.i.d. either way). All B·K chains step
  together, their noise drawn for all rows at once (x_T, then one draw a step) and only from ``generator``;
  the network runs ``chunk`` rows at a time, which bounds memory (the futures do not depend on it, up to
  rounding).

**The SPL variant** (``head: spl``, needs ``target: x0``). The head replaces the output projection, per
token: the DCT acts on time only, so a token's D-vector still splits by joint, and joint j's 3 coefficients
come from a small MLP on [the token's context, its parent's predicted coefficients] (the same frequency: a
bone vector is a difference of two joints' positions, and the DCT is linear, so parent and child relate per
coefficient as they do per frame). A kinematic prior means nothing on noise, so the SPL variant predicts
the clean coefficients x̂₀ and the DDIM update uses ε̂ = (x_t − √ᾱ_t x̂₀)/√(1 − ᾱ_t); each joint MLP's last
layer is zero-initialised, as the authors' output layer. ``target: x0`` with the ``linear`` head is the
x̂₀-predicting variant without the SPL, so the two changes (the target and the structure) are compared
separately.

``predict`` is the noise-free chain: x_T = 0, no fresh noise in the completion, the condition kept.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import StrEnum

import torch
import torch.nn.functional as F
from torch import nn

from posecast.errors import InputError
from posecast.models import diffusion
from posecast.models.base import ModelOutput, MotionModel, standard_normal
from posecast.models.dct import dct_matrix
from posecast.models.dropout import Dropout
from posecast.models.heads import HeadSpec, SPLHead, build_head
from posecast.models.options import Options, config_section, fraction, positive, probability
from posecast.models.registry import register_model
from posecast.skeleton import Skeleton

__all__ = ["HumanMAC", "HumanMACConfig", "DiffusionTarget", "Axis", "Denoiser", "timestep_embedding"]


class DiffusionTarget(StrEnum):
    noise = "noise"  # ε̂ (the authors')
    x0 = "x0"  # the clean coefficients x̂₀ (needed by the SPL head)


class Axis(StrEnum):
    x = "x"
    y = "y"
    z = "z"


@dataclass(frozen=True)
class HumanMACConfig(Options):
    """coefficients: n, the DCT coefficients kept; blocks: L (even); width: W; ffn: F; heads; dropout;
    steps: S, the diffusion steps; ddim_steps: the sampler's; mod_train / mod_test: the probability that
    the condition is kept in a training batch / for a sample index; target: what the network predicts;
    augment: the rotation and negations in training; vertical: the data's up axis (z for the positions
    stores); chunk: chains the network denoises at once. Defaults: the authors' HumanEva-I
    configuration (``cfg/humaneva.yml``)."""

    coefficients: int = positive(10)
    blocks: int = positive(4)
    width: int = positive(512)
    ffn: int = positive(1024)
    heads: int = positive(8)
    dropout: float = fraction(0.2)
    steps: int = positive(1000)
    ddim_steps: int = positive(100)
    mod_train: float = probability(1.0)
    mod_test: float = probability(0.5)
    target: DiffusionTarget = DiffusionTarget.noise
    augment: bool = True
    vertical: Axis = Axis.z
    chunk: int = positive(4096)

    def __post_init__(self):
        super().__post_init__()
        s = config_section(self)
        if self.blocks % 2:
            raise InputError(f"{s}.blocks={self.blocks}: the long skips pair block i with block L−1−i; give an even L")
        if self.width % self.heads:
            raise InputError(f"{s}.width={self.width} must be a multiple of {s}.heads={self.heads}")
        if self.ddim_steps > self.steps - 1:
            raise InputError(f"{s}.ddim_steps={self.ddim_steps} must be below {s}.steps={self.steps}")


def timestep_embedding(t: torch.Tensor, dim: int, *, max_period: float = 10000.0) -> torch.Tensor:
    """Levels ``(R,)`` → ``(R, dim)``: [cos(t·f_i), sin(t·f_i)], f_i = exp(−ln(max_period)·i/(dim/2))."""
    half = dim // 2
    freqs = torch.exp(-math.log(max_period) * torch.arange(half, dtype=torch.float32, device=t.device) / half)
    args = t.float()[:, None] * freqs[None]  # (R, dim/2)
    emb = torch.cat([torch.cos(args), torch.sin(args)], dim=-1)
    return F.pad(emb, (0, dim % 2))  # an odd dim gets one zero


class Stylization(nn.Module):
    """A residual branch's output: y ← Linear(dropout(SiLU(LN(y)(1 + scale) + shift))), (scale, shift) from emb."""

    def __init__(self, width: int, dropout: float):
        super().__init__()
        self.emb = nn.Linear(width, 2 * width)
        self.norm = nn.LayerNorm(width)
        self.dropout = Dropout(dropout)
        self.out = nn.Linear(width, width)
        nn.init.zeros_(self.out.weight)
        nn.init.zeros_(self.out.bias)

    def forward(self, y: torch.Tensor, emb: torch.Tensor) -> torch.Tensor:
        scale, shift = self.emb(F.silu(emb)).unsqueeze(1).chunk(2, dim=-1)  # (R, 1, W) each
        return self.out(self.dropout(F.silu(self.norm(y) * (1 + scale) + shift)))


class Block(nn.Module):
    """Self-attention then FFN, each a residual branch through its stylization."""

    def __init__(self, width: int, ffn: int, heads: int, dropout: float):
        super().__init__()
        self.heads, self.p = heads, dropout
        self.norm = nn.LayerNorm(width)
        self.query = nn.Linear(width, width, bias=False)
        self.key = nn.Linear(width, width, bias=False)
        self.value = nn.Linear(width, width, bias=False)
        self.attn_out = Stylization(width, dropout)
        self.ffn_in = nn.Linear(width, ffn)
        self.ffn_drop = Dropout(dropout)
        self.ffn_out = nn.Linear(ffn, width)
        nn.init.zeros_(self.ffn_out.weight)
        nn.init.zeros_(self.ffn_out.bias)
        self.ffn_style = Stylization(width, dropout)

    def forward(self, h: torch.Tensor, emb: torch.Tensor) -> torch.Tensor:
        rows, tokens, width = h.shape
        x = self.norm(h)
        q, k, v = (
            lin(x).view(rows, tokens, self.heads, -1).transpose(1, 2) for lin in (self.query, self.key, self.value)
        )
        y = F.scaled_dot_product_attention(q, k, v, dropout_p=self.p if self.training else 0.0)  # (R, heads, n, W/h)
        h = h + self.attn_out(y.transpose(1, 2).reshape(rows, tokens, width), emb)
        y = self.ffn_out(self.ffn_drop(F.gelu(self.ffn_in(h))))  # no pre-norm (the authors')
        return h + self.ffn_style(y, emb)


class Denoiser(nn.Module):
    """``(R, n, D)`` noisy coefficients, levels ``(R,)``, condition ``(R, n, D)`` and its keep flag ``(R,)``
    → ``(R, n, D)``, the network's prediction (ε̂ or x̂₀)."""

    def __init__(self, options: HumanMACConfig, *, features: int, head: nn.Module):
        super().__init__()
        n, width = options.coefficients, options.width
        self.positions = nn.Parameter(torch.randn(n, width))
        self.embed = nn.Linear(features, width)
        self.cond = nn.Linear(n * features, width)
        self.time = nn.Sequential(nn.Linear(width, width), nn.SiLU(), nn.Linear(width, width))
        self.blocks = nn.ModuleList(
            Block(width, options.ffn, options.heads, options.dropout) for _ in range(options.blocks)
        )
        self.head = head

    def forward(self, x: torch.Tensor, t: torch.Tensor, cond: torch.Tensor, keep: torch.Tensor) -> torch.Tensor:
        emb = self.time(timestep_embedding(t, self.positions.shape[1]).to(x.dtype))  # (R, W)
        emb = emb + keep.to(x.dtype)[:, None] * self.cond(cond.flatten(1))  # a dropped condition adds 0
        h = self.embed(x) + self.positions[: x.shape[1]]  # (R, n, W)
        skips, half = [], len(self.blocks) // 2
        for i, block in enumerate(self.blocks):
            if i < half:
                skips.append(h)
                h = block(h, emb)
            else:
                h = block(h, emb) + skips.pop()  # block L−1−i's input
        return self.head(h)  # (R, n, D)


@register_model(
    "humanmac",
    options=HumanMACConfig,
    representations=("xyz",),
    # 3 DCT coefficients of 7-frame windows, a 4-step sampler; x0, so that the SPL head fits too
    tiny={
        "coefficients": 3,
        "blocks": 2,
        "width": 8,
        "ffn": 12,
        "heads": 2,
        "steps": 20,
        "ddim_steps": 4,
        "target": "x0",
    },
)
class HumanMAC(MotionModel):
    stochastic = True
    default_loss = "none"  # the objective is the model's own (extra_loss)

    def __init__(self, options: HumanMACConfig, *, head: HeadSpec, skeleton: Skeleton, rep: str):
        super().__init__(skeleton=skeleton, rep=rep, head=head)
        self.default_loss = "none"
        if head.name == "spl" and options.target != DiffusionTarget.x0:
            raise InputError(
                "model.humanmac.target=noise with head spl: the SPL's kinematic prior means nothing on noise; "
                "set model.humanmac.target=x0"
            )
        self.options = options
        out = build_head(head, context_size=options.width, skeleton=skeleton, rep=rep)
        _zero_output_layer(out)
        self.net = Denoiser(options, features=self.feature_size, head=out)
        alpha_bar = diffusion.cumulative_alphas(diffusion.cosine_betas(options.steps))
        self.register_buffer("alpha_bar", alpha_bar, persistent=False)  # (S,) float64
        self.levels = diffusion.ddim_levels(options.steps, options.ddim_steps)
        self.loss_terms: dict[str, float] = {}

    # --- the DCT of a window ------------------------------------------------------------------------
    def _dct(self, frames: int, like: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """The first n rows of the DCT ``(n, T)`` and the first n columns of its inverse ``(T, n)``."""
        n = self.options.coefficients
        if n > frames:
            raise InputError(
                f"HumanMAC keeps model.humanmac.coefficients={n} of a {frames}-frame window: too few frames"
            )
        dct = dct_matrix(frames).to(device=like.device, dtype=like.dtype)
        return dct[:n], dct.T[:, :n]

    @staticmethod
    def _padded(seed: torch.Tensor, frames: int) -> torch.Tensor:
        """The observation padded with its last frame to ``frames`` frames ``(B, T, D)``."""
        return torch.cat([seed, seed[:, -1:].expand(-1, frames - seed.shape[1], -1)], dim=1)

    # --- training ---------------------------------------------------------------------------------
    def forward(self, seed: torch.Tensor, target: torch.Tensor) -> ModelOutput:
        """One denoising step at a random level: the network's prediction (ε̂ or x̂₀, ``(B, n, D)``), what it
        must match, and their MSE as the whole loss."""
        self._check(seed, target)
        o = self.options
        window = torch.cat([seed, target], dim=1)  # (B, T, D)
        keep = torch.rand((), device=seed.device) < o.mod_train  # one coin a batch
        if self.training and o.augment:
            window = self._augment(window)
        dct, _ = self._dct(window.shape[1], window)
        x0 = dct @ window  # (B, n, D)
        cond = dct @ self._padded(window[:, : seed.shape[1]], window.shape[1])  # (B, n, D)
        t = torch.randint(1, o.steps, (seed.shape[0],), device=seed.device)  # uniform in [1, S − 1]
        noise = torch.randn_like(x0)
        x_t = diffusion.noised(x0, noise, diffusion.at(self.alpha_bar, t, like=x0))
        out = self.net(x_t, t, cond, keep.expand(seed.shape[0]))
        goal = noise if o.target == DiffusionTarget.noise else x0
        loss = F.mse_loss(out, goal)
        self.loss_terms = {"mse": float(loss.detach())}
        return ModelOutput(out, goal, loss)

    def _augment(self, window: torch.Tensor) -> torch.Tensor:
        """``(B, T, D)`` → the same batch rotated about the vertical axis and negated along the horizontal
        ones, each with p 0.5 (one draw a batch, from torch's RNG)."""
        coins = torch.rand(3, device=window.device) < 0.5  # rotate, negate the first, negate the second
        theta = torch.rand((), device=window.device, dtype=window.dtype) * (2 * math.pi)
        up = "xyz".index(self.options.vertical)
        a, b = (up + 1) % 3, (up + 2) % 3  # the horizontal axes, in right-handed order
        cos, sin = torch.cos(theta), torch.sin(theta)
        m = torch.eye(3, dtype=window.dtype, device=window.device)
        rotation = m.clone()
        rotation[a, a], rotation[a, b], rotation[b, a], rotation[b, b] = cos, -sin, sin, cos
        flips = torch.ones(3, dtype=window.dtype, device=window.device)
        flips[a] = torch.where(coins[1], -1.0, 1.0)
        flips[b] = torch.where(coins[2], -1.0, 1.0)
        transform = torch.where(coins[0], rotation, m) * flips[:, None]  # negate after rotating
        joints = window.unflatten(-1, (-1, 3))  # (B, T, V, 3)
        # v ← flips ⊙ (R v); the authors multiply row vectors by R(θ), a rotation by −θ: the same distribution
        return (joints @ transform.T).flatten(-2)

    # --- sampling ---------------------------------------------------------------------------------
    @torch.no_grad()
    def sample(
        self, seed: torch.Tensor, num_frames: int, num_samples: int, *, generator: torch.Generator | None = None
    ) -> torch.Tensor:
        """``(B, Ts, D)`` → ``(B, K, num_frames, D)``: K DDIM chains a seed, completed after every step."""
        self._check(seed)
        device = generator.device if generator is not None else seed.device
        coins = torch.rand(num_samples, generator=generator, device=device).to(seed.device)
        keep = coins < self.options.mod_test  # (K,): one coin a sample index
        return self._chains(seed, num_frames, keep, generator=generator, noise=True)

    @torch.no_grad()
    def predict(self, seed: torch.Tensor, num_frames: int) -> torch.Tensor:
        """The noise-free chain (x_T = 0, no fresh noise in the completion, the condition kept): ``(B, T, D)``."""
        self._check(seed)
        keep = torch.ones(1, dtype=torch.bool, device=seed.device)
        return self._chains(seed, num_frames, keep, generator=None, noise=False)[:, 0]

    def _chains(
        self, seed: torch.Tensor, num_frames: int, keep: torch.Tensor, *, generator, noise: bool
    ) -> torch.Tensor:
        """K chains a seed (``keep`` ``(K,)``: which sample indices see the condition) → ``(B, K, T, D)``.

        The state of all B·K chains is small (n·D values each) and steps together, its noise drawn for all
        rows at once (x_T, then one draw a step, the authors' order); only the network runs in chunks of
        ``chunk`` rows, so the chunk size bounds memory without changing the futures (up to rounding).
        """
        batch, seen, features = seed.shape
        k, frames = keep.shape[0], seen + num_frames
        dct, idct = self._dct(frames, seed)  # (n, T), (T, n)
        cond = (dct @ self._padded(seed, frames)).repeat_interleave(k, dim=0)  # (B·K, n, D), window-major
        keep = keep.repeat(batch)  # row b·K + j keeps the condition iff sample j does

        def draw() -> torch.Tensor:
            return standard_normal(cond.shape, like=cond, generator=generator) if noise else torch.zeros_like(cond)

        x = draw()  # x_T
        for t, t_prev in self.levels:
            x = self.denoise_step(x, t, t_prev, cond, keep)
            x = self.complete(x, cond, draw(), t_prev, seen=seen, dct=dct, idct=idct)
        future = (idct @ x)[:, seen:]  # (B·K, num_frames, D)
        return future.view(batch, k, num_frames, features)

    def denoise_step(self, x: torch.Tensor, t: int, t_prev: int, cond: torch.Tensor, keep: torch.Tensor):
        """One DDIM step (η = 0) from level t to t' on ``(R, n, D)``, the network run ``chunk`` rows at a time."""
        levels = torch.full((x.shape[0],), t, device=x.device, dtype=torch.long)
        size = self.options.chunk
        out = torch.cat(
            [
                self.net(x[i : i + size], levels[i : i + size], cond[i : i + size], keep[i : i + size])
                for i in range(0, x.shape[0], size)
            ]
        )
        alpha_t = diffusion.at(self.alpha_bar, t, like=x)
        if self.options.target == DiffusionTarget.noise:
            eps, x0 = out, diffusion.x0_from_eps(x, out, alpha_t)
        else:
            eps, x0 = diffusion.eps_from_x0(x, out, alpha_t), out
        return diffusion.ddim_step(x0, eps, diffusion.at(self.alpha_bar, t_prev, like=x))

    def complete(self, x, cond, noise, t_prev: int, *, seen: int, dct, idct) -> torch.Tensor:
        """The masked completion at level t': the observed frames from the condition noised to t' (with
        ``noise``), the future from x; in time through ``idct`` ``(T, n)``, back through ``dct`` ``(n, T)``."""
        known = idct @ diffusion.noised(cond, noise, diffusion.at(self.alpha_bar, t_prev, like=x))  # (R, T, D)
        unknown = idct @ x
        return dct @ torch.cat([known[:, :seen], unknown[:, seen:]], dim=1)


def _zero_output_layer(head: nn.Module) -> None:
    """Zero the last layer of the output head (the authors' zero-initialised projection; the SPL's joint
    MLPs' last layers)."""
    with torch.no_grad():
        if isinstance(head, SPLHead):
            head.output_weight.zero_()
            head.output_bias.zero_()
        elif isinstance(getattr(head, "out", None), nn.Linear):  # LinearHead / DenseHead: the last Linear
            head.out.weight.zero_()
            head.out.bias.zero_()  # another registered head keeps its own initialisation
