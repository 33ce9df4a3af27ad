"""Body realism of predicted joint positions: how far bone lengths drift where a body has fixed bones.

Diverse generative predictions break bodies apart: limbs stretch and shrink from sample to sample and
from frame to frame (SkeletonDiffusion, Curreli et al. 2025, reports limb-length variance and jitter).
:func:`bone_length_spread` measures it as the standard deviation of each bone's length over samples and
frames, averaged over the bones; it is zero for a rigid skeleton. Ground truth is not always rigid:
HumanEva-I's joints are averaged marker points whose bone lengths vary by up to ~2 cm within a chunk
(docs/datasets.md), so compare a model's spread with the data's, not with zero.
"""

from __future__ import annotations

from collections.abc import Sequence

import torch

__all__ = ["bone_lengths", "bone_length_spread"]


def bone_lengths(positions: torch.Tensor, parents: Sequence[int]) -> torch.Tensor:
    """``(..., J, 3)`` positions → ``(..., B)``: the length of every bone ``j → parents[j]`` (joints with
    ``parents[j] >= 0``, in joint order).

    Positions with the root subtracted and dropped (the stochastic protocols' vectors) lose the bones to
    the root: put the root back (zeros) and use the full skeleton's parents to keep them.
    """
    parents = [int(p) for p in parents]
    if positions.shape[-2:] != (len(parents), 3):
        raise ValueError(
            f"positions must be (..., {len(parents)}, 3) for {len(parents)} parents, got {tuple(positions.shape)}"
        )
    children = [j for j, p in enumerate(parents) if p >= 0]
    ends = torch.tensor(children, device=positions.device)
    starts = torch.tensor([parents[j] for j in children], device=positions.device)
    bones = positions.index_select(-2, ends) - positions.index_select(-2, starts)  # (..., B, 3)
    return torch.linalg.vector_norm(bones, dim=-1)


def bone_length_spread(
    positions: torch.Tensor, parents: Sequence[int], *, dims: Sequence[int] | None = None
) -> torch.Tensor:
    """The spread of bone lengths: per bone, the standard deviation of its length over the leading axes
    ``dims`` of ``positions`` ``(..., J, 3)`` (all leading axes if None), then the mean over bones.

    Population standard deviation (divided by the count, not count − 1), in the unit of ``positions``.
    E.g. ``(N, K, T, J, 3)`` predictions with ``dims=(1, 2)`` give ``(N,)``: each window's spread over its
    K samples and T frames.
    """
    lengths = bone_lengths(positions, parents)  # (..., B)
    lead = lengths.dim() - 1
    dims = tuple(range(lead)) if dims is None else tuple(int(d) for d in dims)
    if any(not 0 <= d < lead for d in dims):
        raise ValueError(f"dims {list(dims)} must index the {lead} leading axes of positions {tuple(positions.shape)}")
    return lengths.std(dim=dims, correction=0).mean(-1) if dims else torch.zeros_like(lengths).mean(-1)
