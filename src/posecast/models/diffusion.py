"""Denoising diffusion: the cosine noise schedule, the forward noising, and the deterministic DDIM step.

Any denoiser over any tensor shape; ``models/humanmac.py`` uses it (docs/models/humanmac.md).

- Cosine schedule (Nichol & Dhariwal 2021): ``ᾱ(t) = cos²(π/2 · (t/S + s)/(1 + s))`` normalised by
  ``ᾱ(0)``, ``β_t = 1 − ᾱ(t + 1)/ᾱ(t)`` for t = 0 … S − 1, clipped at 0.999; the cumulative product the
  noising uses is then ``ᾱ_t = Π_{i ≤ t} (1 − β_i)`` — index t already includes step t, so ``ᾱ_0 = 1 − β_0``
  is not 1 (HumanMAC's convention: its last DDIM step lands on index 0, not on the data).
- Noising: ``x_t = √ᾱ_t x₀ + √(1 − ᾱ_t) ε``.
- DDIM (Song et al. 2021) with η = 0: from the prediction (x̂₀, ε̂) at level t, ``x_{t'} = √ᾱ_{t'} x̂₀ +
  √(1 − ᾱ_{t'}) ε̂`` — no noise, no clipping. A network that predicts ε gives ``x̂₀ = (x_t − √(1 − ᾱ_t) ε̂)/√ᾱ_t``;
  one that predicts x₀ gives ``ε̂ = (x_t − √ᾱ_t x̂₀)/√(1 − ᾱ_t)``: the same update either way.
- Step schedule: ``stride = S // steps``; levels ``1, 1 + stride, …`` (HumanMAC: 1, 11, …, 991 for 100 of
  1,000), each stepping down to the one before it and the first to 0.

The schedule is computed in float32 (the authors') and kept in float64; :func:`at` reads it in the dtype of
the data.
"""

from __future__ import annotations

import math

import torch

__all__ = [
    "cosine_betas",
    "cumulative_alphas",
    "ddim_levels",
    "at",
    "noised",
    "ddim_step",
    "x0_from_eps",
    "eps_from_x0",
]


def cosine_betas(
    steps: int, *, s: float = 0.008, max_beta: float = 0.999, dtype: torch.dtype = torch.float32
) -> torch.Tensor:
    """``(steps,)`` float64: the cosine schedule's β_t (see the module docstring), computed in ``dtype``.

    float32 by default, as HumanMAC computes it: its β₀ is 4.1246e-5 where float64 gives 4.1284e-5 (the
    cancellation in 1 − ᾱ(1)/ᾱ(0)); ``ᾱ`` agrees to 2e-7. The authors' numbers are the ones a trained
    model's levels mean.
    """
    t = torch.linspace(0, steps, steps + 1, dtype=dtype) / steps
    alpha_bar = torch.cos((t + s) / (1 + s) * math.pi * 0.5) ** 2
    alpha_bar = alpha_bar / alpha_bar[0]
    return (1 - alpha_bar[1:] / alpha_bar[:-1]).clamp(0, max_beta).double()


def cumulative_alphas(betas: torch.Tensor) -> torch.Tensor:
    """``ᾱ_t = Π_{i ≤ t} (1 − β_i)``, same shape and dtype."""
    return torch.cumprod(1 - betas, dim=0)


def ddim_levels(steps: int, ddim_steps: int) -> list[tuple[int, int]]:
    """The DDIM chain as ``(t, t')`` pairs in the order they run: from the noisiest level down, each
    ``t`` stepping to ``t'`` (the last pair ends at 0)."""
    if not 1 <= ddim_steps <= steps:
        raise ValueError(f"ddim_steps must lie in [1, {steps}], got {ddim_steps}")
    levels = list(range(0, steps, steps // ddim_steps))[:ddim_steps]
    levels = [t + 1 for t in levels]  # 1, 1 + stride, ...
    previous = [0, *levels[:-1]]
    return list(zip(reversed(levels), reversed(previous), strict=True))


def at(alpha_bar: torch.Tensor, t: torch.Tensor | int, *, like: torch.Tensor) -> torch.Tensor:
    """ᾱ at level(s) ``t`` shaped to broadcast against ``like`` ``(R, ...)``: ``(R, 1, …)`` for a tensor of R
    levels, a 0-d tensor for one level; in ``like``'s dtype and device."""
    if isinstance(t, int):
        return alpha_bar[t].to(like)
    value = alpha_bar.to(like.device)[t].to(like.dtype)  # (R,)
    return value.view(-1, *([1] * (like.dim() - 1)))


def noised(x0: torch.Tensor, noise: torch.Tensor, alpha_bar_t: torch.Tensor) -> torch.Tensor:
    """``x_t = √ᾱ_t x₀ + √(1 − ᾱ_t) ε`` (``alpha_bar_t`` broadcast, e.g. from :func:`at`)."""
    return alpha_bar_t.sqrt() * x0 + (1 - alpha_bar_t).sqrt() * noise


def x0_from_eps(x_t: torch.Tensor, eps: torch.Tensor, alpha_bar_t: torch.Tensor) -> torch.Tensor:
    """The clean sample a noise prediction implies: ``(x_t − √(1 − ᾱ_t) ε̂) / √ᾱ_t``."""
    return (x_t - (1 - alpha_bar_t).sqrt() * eps) / alpha_bar_t.sqrt()


def eps_from_x0(x_t: torch.Tensor, x0: torch.Tensor, alpha_bar_t: torch.Tensor) -> torch.Tensor:
    """The noise a clean-sample prediction implies: ``(x_t − √ᾱ_t x̂₀) / √(1 − ᾱ_t)``."""
    return (x_t - alpha_bar_t.sqrt() * x0) / (1 - alpha_bar_t).sqrt()


def ddim_step(x0: torch.Tensor, eps: torch.Tensor, alpha_bar_prev: torch.Tensor) -> torch.Tensor:
    """DDIM with η = 0: ``x_{t'} = √ᾱ_{t'} x̂₀ + √(1 − ᾱ_{t'}) ε̂``."""
    return noised(x0, eps, alpha_bar_prev)
