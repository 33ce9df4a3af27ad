"""Euler-angle error of previous work (Martinez et al.), in its two protocol flavours."""

from __future__ import annotations

import torch

from posecast.rotations import rotmat_to_euler_martinez

__all__ = [
    "euler_error_batched",
    "euler_error_from_angles",
    "euler_error_from_difference",
    "euler_error_per_sample",
    "STD_THRESHOLD",
]

#: dimensions whose ground-truth std is at most this are not scored (docs/protocols/rotation.md#the-metrics).
STD_THRESHOLD = 1e-4


def _masked_l2(pred_euler: torch.Tensor, target_euler: torch.Tensor, keep: torch.Tensor) -> torch.Tensor:
    return _masked_norm(pred_euler - target_euler, keep)


def _masked_norm(diff: torch.Tensor, keep: torch.Tensor) -> torch.Tensor:
    return (diff * keep).square().sum(-1).sqrt()


def euler_error_batched(pred: torch.Tensor, target: torch.Tensor, *, batch_size: int | None = None) -> torch.Tensor:
    """AMASS-protocol Euler error: (N, T, J, 3, 3) local rotations → (N, T).

    Every rotation becomes Martinez Euler angles; a dimension (joint × angle) is kept where the
    target's std over the whole evaluation batch (samples × frames) exceeds 1e-4; the error of a
    frame is one L2 norm over all kept dimensions (not a mean over joints).
    ``batch_size`` splits the N samples into consecutive batches, each with its own mask.
    """
    pred_e = rotmat_to_euler_martinez(pred).flatten(2)  # (N, T, J·3)
    target_e = rotmat_to_euler_martinez(target).flatten(2)
    return euler_error_from_angles(pred_e, target_e, batch_size=batch_size)


def euler_error_from_angles(
    pred_e: torch.Tensor, target_e: torch.Tensor, *, batch_size: int | None = None
) -> torch.Tensor:
    """:func:`euler_error_batched` from Martinez Euler angles (N, T, J·3) already computed → (N, T).

    Lets a caller convert once and score several horizons (the mask of a t-frame prediction is
    that of the first t frames).
    """
    return euler_error_from_difference(pred_e - target_e, target_e, batch_size=batch_size)


def euler_error_from_difference(
    diff: torch.Tensor, target_e: torch.Tensor, *, batch_size: int | None = None
) -> torch.Tensor:
    """:func:`euler_error_from_angles` from ``pred_e − target_e`` (N, T, J·3) and ``target_e``: a caller
    that keeps only the difference holds one array fewer."""
    n, t = diff.shape[:2]
    # protocol: docs/protocols/rotation.md#amass-spl — the mask is per evaluation batch of `batch_size` samples (256 in
    # SPL's evaluation), std over all of that batch's frames, population std as numpy computes it.
    size = n if batch_size is None else batch_size
    batch_of = torch.arange(n, device=target_e.device) // size  # (N,)
    num_batches = int(batch_of[-1]) + 1 if n else 0
    counts = torch.bincount(batch_of, minlength=num_batches).to(target_e.dtype) * t  # (NB,)
    sums = torch.zeros(num_batches, target_e.shape[-1], dtype=target_e.dtype, device=target_e.device)
    sums.index_add_(0, batch_of, target_e.sum(1))
    means = sums / counts[:, None]
    squares = torch.zeros_like(sums).index_add_(0, batch_of, (target_e - means[batch_of][:, None]).square().sum(1))
    std = (squares / counts[:, None]).sqrt()  # (NB, J·3)
    keep = (std > STD_THRESHOLD).to(target_e.dtype)[batch_of][:, None]  # (N, 1, J·3)
    return _masked_norm(diff, keep)


def euler_error_per_sample(
    pred: torch.Tensor, target: torch.Tensor, *, ignore_root: bool = True, mask_from: torch.Tensor | None = None
) -> torch.Tensor:
    """H3.6M SRNN-protocol Euler error: (N, T, J, 3, 3) local rotations → (N, T).

    As Martinez's evaluation: the root's three angles are zeroed, and per sample the dimensions
    whose target std over that sample's frames exceeds 1e-4 are kept (docs/protocols/rotation.md#h36m-srnn).
    ``mask_from`` (N, W, J, 3, 3): take the std over these true frames instead (CMU: seed and target,
    docs/protocols/rotation.md#cmu-euler-8).
    """
    pred_e = rotmat_to_euler_martinez(pred).flatten(2)  # (N, T, J·3)
    target_e = rotmat_to_euler_martinez(target).flatten(2)
    if ignore_root:
        # protocol: docs/protocols/rotation.md#h36m-srnn — root rotation dims 0–2 are zeroed in both before the mask.
        pred_e = pred_e.clone()
        target_e = target_e.clone()
        pred_e[..., :3] = 0
        target_e[..., :3] = 0
    # protocol: docs/protocols/rotation.md#h36m-srnn — the mask is per sample, over its target frames (CMU's: all 75).
    source = target_e if mask_from is None else rotmat_to_euler_martinez(mask_from).flatten(2)
    keep = (source.std(dim=1, unbiased=False, keepdim=True) > STD_THRESHOLD).to(target_e.dtype)  # (N, 1, J·3)
    if ignore_root:
        keep[..., :3] = 0
    return _masked_l2(pred_e, target_e, keep)
