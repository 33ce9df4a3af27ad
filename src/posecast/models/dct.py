"""The orthonormal DCT-II matrix that siMLPe, LTD and HisRepItself run their frames through (one home)."""

from __future__ import annotations

import math

import torch

__all__ = ["dct_matrix"]


def dct_matrix(n: int) -> torch.Tensor:
    """The orthonormal DCT-II matrix ``(n, n)`` float64: coefficients = ``D @ frames``,
    frames = ``Dᵀ @ coefficients`` (orthonormal: the inverse the authors compute is ``Dᵀ``).
    """
    k = torch.arange(n, dtype=torch.float64)[:, None]
    i = torch.arange(n, dtype=torch.float64)[None, :]
    weight = torch.full((n, 1), math.sqrt(2.0 / n), dtype=torch.float64)
    weight[0] = math.sqrt(1.0 / n)
    return weight * torch.cos(math.pi * (i + 0.5) * k / n)
