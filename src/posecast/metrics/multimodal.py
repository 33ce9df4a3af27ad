"""The multimodal ground truth of the diverse-futures benchmark (DLow's, pooled over all test windows) and the
two averaging rules that depend on it: all windows, or only those whose set holds more than themselves."""

from __future__ import annotations

from dataclasses import dataclass

import torch

from posecast.errors import InputError, all_finite, check_choice

__all__ = ["AVERAGING_RULES", "MultimodalSets", "Averaged", "multimodal_sets", "average"]

#: ``all``: DLow, DivSamp, HumanMAC, BeLFusion; ``skip-singletons``: GSPS, STARS.
AVERAGING_RULES = ("all", "skip-singletons")


@dataclass(frozen=True)
class MultimodalSets:
    """M_i for every window i, in CSR form: ``indices[offsets[i]:offsets[i + 1]]`` ascending, i included.

    ``indices`` (P,) int64, ``offsets`` (N + 1,) int64, both on the CPU.
    """

    indices: torch.Tensor
    offsets: torch.Tensor
    threshold: float

    @property
    def num_windows(self) -> int:
        return self.offsets.numel() - 1

    @property
    def sizes(self) -> torch.Tensor:
        """(N,) int64: |M_i|, at least 1."""
        return self.offsets.diff()

    @property
    def singletons(self) -> torch.Tensor:
        """Indices of the windows whose set holds only themselves."""
        return (self.sizes == 1).nonzero().flatten()

    def members(self, i: int) -> torch.Tensor:
        return self.indices[self.offsets[i] : self.offsets[i + 1]]


def multimodal_sets(last_observed, *, threshold: float = 0.5, block: int = 128) -> MultimodalSets:
    """M_i = {j : ‖x_i − x_j‖ < threshold} over the last observed poses ``last_observed`` (N, D).

    The poses of all test windows are pooled (subjects and actions together). Distances are float64,
    ``block`` rows at a time, through ‖a‖² + ‖b‖² − 2a·b; the pairs whose squared distance lies within
    that formula's rounding bound of threshold² are decided again by the direct ‖a − b‖, as
    ``scipy.spatial.distance.pdist`` computes it.
    """
    x = torch.as_tensor(last_observed).to(device="cpu", dtype=torch.float64)
    if x.ndim != 2 or x.shape[0] == 0:
        raise InputError(f"last observed poses must have shape (N, D) with N ≥ 1, got {tuple(x.shape)}")
    if not all_finite(x):
        raise InputError("last observed poses hold NaN or Inf values")
    if not threshold > 0:
        raise InputError(f"multimodal threshold must be > 0, got {threshold}")
    sq = x.square().sum(1)  # (N,)
    limit = float(threshold) ** 2
    # rounding bound of ‖a‖² + ‖b‖² − 2a·b, a few ulps of the largest ‖a‖² + ‖b‖² per term
    tol = 8 * x.shape[1] * torch.finfo(torch.float64).eps * 2 * float(sq.max())
    indices, counts = [], []
    for begin in range(0, x.shape[0], block):
        rows = slice(begin, begin + block)
        dist_sq = torch.addmm(sq[rows, None] + sq[None], x[rows], x.T, alpha=-2)  # (b, N)
        # protocol: docs/protocols/stochastic.md#the-multimodal-ground-truth — strict "<", i ∈ M_i, pooled.
        near = dist_sq < limit
        unsure = ((dist_sq - limit).abs_() <= tol).nonzero()
        if unsure.numel():  # decided again directly, as scipy's pdist computes them
            i, j = unsure[:, 0], unsure[:, 1]
            near[i, j] = torch.linalg.vector_norm(x[begin + i] - x[j], dim=-1) < threshold
        counts.append(near.sum(1))
        indices.append(near.nonzero()[:, 1])  # row-major: each row's members ascending
    offsets = torch.cat([torch.zeros(1, dtype=torch.int64), torch.cat(counts).cumsum(0)])
    return MultimodalSets(torch.cat(indices), offsets, float(threshold))


@dataclass(frozen=True)
class Averaged:
    """Metrics averaged over windows by one rule (``all`` or ``skip-singletons``), in metres."""

    rule: str
    num_windows: int
    values: dict

    def as_dict(self) -> dict:
        return {"rule": self.rule, "num_windows": self.num_windows, **self.values}


def average(per_window: dict, sizes, *, rule: str) -> Averaged:
    """Means of the (N,) per-window values by ``rule``: ``all`` windows, or ``skip-singletons``
    (only windows with |M_i| > 1, for every metric, APD, ADE and FDE too)."""
    check_choice("rule", rule, AVERAGING_RULES)
    sizes = torch.as_tensor(sizes)
    # protocol: docs/protocols/stochastic.md#averaging-rules-name-the-rule-in-every-table — GSPS and STARS drop the
    # singleton windows from every metric; DLow, HumanMAC and BeLFusion keep all windows.
    keep = torch.ones_like(sizes, dtype=torch.bool) if rule == "all" else sizes > 1
    values = {}
    for name, value in per_window.items():
        value = torch.as_tensor(value, dtype=torch.float64)
        if value.shape != sizes.shape:
            raise InputError(f"per-window {name} has shape {tuple(value.shape)}, the sets {tuple(sizes.shape)}")
        values[name] = float(value[keep.to(value.device)].mean())
    return Averaged(rule, int(keep.sum()), values)
