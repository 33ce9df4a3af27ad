"""The diverse-futures benchmark of DLow, GSPS, STARS, HumanMAC and BeLFusion: multimodal ground truth,
per-window APD, ADE, FDE, MMADE, MMFDE (and per-joint variants), streamed chunk by chunk, and the two
averaging rules.

Poses are flat root-relative vectors with the root dropped, joint-major ``[x1, y1, z1, x2, …]``, metres:
a window's future is (T, D), D = 3·J. ``‖·‖`` of the published metrics is the Euclidean norm of a frame's
**whole** D-vector, so "ADE 0.217" on HumanEva-I is about √14 times a mean per-joint error; the mean
per-joint variants are kept under other names (``*_joint``).

A caller feeds chunks of windows::

    sets = multimodal_sets(last_observed)                     # (N, D) → MultimodalSets (metrics.multimodal)
    scorer = StochasticScorer(futures, sets)                   # futures (N, T, D)
    for ids, pred in chunks:                                   # pred (n, K, T, D), any window order
        scorer.add(ids, pred)
    values = scorer.per_window()                               # {"apd": (N,), "ade": (N,), …}
    table = average(values, sets.sizes, rule="skip-singletons")

Memory is bounded by the chunk (and ``budget``), not by N·K: only the N true futures stay.
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np
import torch

from posecast.errors import InputError, all_finite
from posecast.metrics.cmd import motion_curves
from posecast.metrics.multimodal import Averaged, MultimodalSets, average

__all__ = [
    "METRICS",
    "JOINT_METRICS",
    "MULTIMODAL_JOINT_METRICS",
    "StochasticScorer",
    "window_metrics",
    "augmented_futures",
    "score_chunks",
    "best_samples",
]

#: The published metrics (whole-pose norms, metres) and the mean per-joint variants beside them.
METRICS = ("apd", "ade", "fde", "mmade", "mmfde")
JOINT_METRICS = ("ade_joint", "fde_joint")
MULTIMODAL_JOINT_METRICS = ("mmade_joint", "mmfde_joint")
#: elements of the largest temporary of one batch (8 MB of float64)
BUDGET = 1 << 20


def augmented_futures(targets) -> torch.Tensor:
    """(N, T, D) true futures → (T, N, D + 2) float64 rows ``[−2·y, 1, ‖y‖²]`` of every frame, time-major.

    With a frame's prediction written as ``[ŷ, ‖ŷ‖², 1]``, one matrix product gives ‖ŷ − y‖² for all pairs
    of samples and member futures at once (float64: the cancellation costs ~1e-15 m², far below any
    printed digit); time-major, a batch of windows is gathered with no copy before the product.
    """
    y = torch.as_tensor(targets).transpose(0, 1)  # (T, N, D)
    out = torch.empty(*y.shape[:2], y.shape[2] + 2, dtype=torch.float64, device=y.device)
    out[..., :-2] = y
    out[..., -1] = torch.linalg.vector_norm(out[..., :-2], dim=-1).square_()
    out[..., :-2] *= -2
    out[..., -2] = 1
    return out


@torch.no_grad()
def window_metrics(
    pred,
    window_ids,
    *,
    targets,
    sets: MultimodalSets,
    augmented: torch.Tensor | None = None,
    joint: bool = True,
    multimodal_joint: bool = False,
    best: bool = False,
    budget: int = BUDGET,
) -> dict[str, torch.Tensor]:
    """Per-window metrics of one chunk: ``pred`` (n, K, T, D) for the windows ``window_ids`` (n,).

    ``targets`` (N, T, D): the true futures of **all** windows (the multimodal sets reach any of them);
    ``augmented``: their :func:`augmented_futures`, if already at hand. The computation runs on the
    targets' device. Returns (n,) float64 tensors: :data:`METRICS`, :data:`JOINT_METRICS` unless
    ``joint=False``, and :data:`MULTIMODAL_JOINT_METRICS` if ``multimodal_joint`` (|M_i| times the
    per-joint work, so off by default); with ``best``, also ``"best"`` (n,) int64, the sample of least ADE (the
    first of equal ones), and ``"best_frames"`` (n, T), its error at each frame (their mean is the ADE). Windows
    are scored a few at a time, each temporary holding at
    most about ``budget`` elements: small temporaries are reused by the allocator instead of being
    mapped afresh, which on the CPU costs more than the arithmetic.
    """
    targets = torch.as_tensor(targets)
    augmented = augmented_futures(targets) if augmented is None else augmented
    ids = torch.as_tensor(np.asarray(window_ids), dtype=torch.int64).flatten()
    pred = torch.as_tensor(pred).to(targets.device)
    if pred.ndim != 4 or pred.shape[0] != ids.numel() or pred.shape[2:] != targets.shape[1:]:
        raise InputError(
            f"predictions must have shape ({ids.numel()} windows, K, {targets.shape[1]} frames, "
            f"{targets.shape[2]} values), got {tuple(pred.shape)}"
        )
    n, k, t, d = pred.shape
    members, valid = _padded_members(ids, sets)  # (n, m) on the CPU, i itself included
    width = members.shape[1]
    names = METRICS + (JOINT_METRICS if joint else ()) + (MULTIMODAL_JOINT_METRICS if multimodal_joint else ())
    out = {name: torch.empty(n, dtype=torch.float64, device=targets.device) for name in names}
    if best:
        out["best"] = torch.empty(n, dtype=torch.int64, device=targets.device)
        out["best_frames"] = torch.empty(n, t, dtype=torch.float64, device=targets.device)
    step = max(1, budget // (k * t * max(d + 2, width) * (width if multimodal_joint else 1)))
    for begin in range(0, n, step):
        rows = slice(begin, begin + step)
        used = int(valid[rows].sum(1).max())  # this batch's widest set: the padding it needs
        part = _score_batch(
            pred[rows],
            ids[rows].to(targets.device),
            members[rows, :used].to(targets.device),
            valid[rows, :used].to(targets.device),
            targets,
            augmented,
            joint=joint,
            multimodal_joint=multimodal_joint,
        )
        for name, value in part.items():
            if name in out:
                out[name][rows] = value
    return out


def _padded_members(ids: torch.Tensor, sets: MultimodalSets) -> tuple[torch.Tensor, torch.Tensor]:
    """M_i of each window, left-aligned and padded with i itself: (n, m) int64, (n, m) bool (valid slots)."""
    start, size = sets.offsets[ids], sets.sizes[ids]
    slot = torch.arange(int(size.max()) if ids.numel() else 0)
    valid = slot[None] < size[:, None]  # (n, m)
    pos = (start[:, None] + slot[None]).clamp_max(max(sets.indices.numel() - 1, 0))
    return torch.where(valid, sets.indices[pos], ids[:, None]), valid


def _score_batch(pred, ids, members, valid, targets, augmented, *, joint: bool, multimodal_joint: bool) -> dict:
    """All metrics of b windows with m member slots: pred (b, K, T, D), members and valid (b, m)."""
    b, k, t, d = pred.shape
    sizes = valid.sum(1).to(torch.float64)
    # Against the window's own future directly, in float64 (exact for float32 inputs; 0 when perfect).
    err = pred.to(torch.float64, copy=True)
    err -= targets[ids].to(torch.float64)[:, None]  # (b, K, T, D)
    # protocol: docs/protocols/stochastic.md#metrics — ‖·‖ of the whole flattened pose of a frame.
    frame = torch.linalg.vector_norm(err, dim=-1)  # (b, K, T)
    ade, best = frame.mean(-1).min(1)  # (b,): the least ADE over samples and its sample (the first of equals)
    out = {
        "apd": _apd(err),  # differences of errors are differences of samples
        "ade": ade,
        "fde": frame[..., -1].amin(1),
        "best": best,
        "best_frames": frame.gather(1, best[:, None, None].expand(b, 1, t))[:, 0],  # (b, T)
    }
    if joint:  # posecast's per-joint variants: the mean over joints of each joint's distance
        per_joint = torch.linalg.vector_norm(err.view(b, k, t, d // 3, 3), dim=-1)  # (b, K, T, J)
        out["ade_joint"] = per_joint.mean((2, 3)).amin(1)
        out["fde_joint"] = per_joint[:, :, -1].mean(-1).amin(1)
    # Every member future at once: frames as [ŷ, ‖ŷ‖², 1], time-major like ``augmented``: (T, b, K, D + 2).
    rows = torch.empty(t, b, k, d + 2, dtype=torch.float64, device=pred.device)
    rows[..., :d].copy_(pred.permute(2, 0, 1, 3))
    rows[..., d] = torch.linalg.vector_norm(rows[..., :d], dim=-1).square_()
    rows[..., d + 1] = 1
    futures = augmented.index_select(1, members.flatten()).view(t, b, -1, d + 2)  # (T, b, m, D + 2)
    dist = _sqrt_((rows @ futures.transpose(-1, -2)).clamp_min_(0))  # (T, b, K, m)
    ade = dist.mean(0).amin(1)  # (b, m): the minimum over samples for each member separately
    fde = dist[-1].amin(1)
    own = (members == ids[:, None]).to(torch.int64).argmax(1, keepdim=True)  # i's slot in M_i
    ade.scatter_(1, own, out["ade"][:, None])  # i's own term: the direct value
    fde.scatter_(1, own, out["fde"][:, None])
    # protocol: docs/protocols/stochastic.md#metrics — MMADE: the mean over j ∈ M_i (i included) of
    # the minimum over samples against y^(j); a singleton has MMADE = ADE.
    out["mmade"] = (ade * valid).sum(1) / sizes
    out["mmfde"] = (fde * valid).sum(1) / sizes
    if multimodal_joint:
        diff = pred.to(torch.float64)[:, :, None] - targets[members].to(torch.float64)[:, None]  # (b, K, m, T, D)
        per_joint = torch.linalg.vector_norm(diff.view(b, k, -1, t, d // 3, 3), dim=-1).mean(-1)  # (b, K, m, T)
        out["mmade_joint"] = (per_joint.mean(-1).amin(1) * valid).sum(1) / sizes
        out["mmfde_joint"] = (per_joint[..., -1].amin(1) * valid).sum(1) / sizes
    return out


@torch.no_grad()
def best_samples(pred, target) -> tuple[torch.Tensor, torch.Tensor]:
    """The best of K samples by ADE: ``pred`` (n, K, T, D), ``target`` (n, T, D) → (n,) int64 sample indices (the
    first of equal ones) and (n, T) float64 their errors at each frame (‖·‖ of the whole pose vector), as
    :func:`window_metrics` scores them."""
    pred, target = torch.as_tensor(pred), torch.as_tensor(target)
    if pred.ndim != 4 or target.ndim != 3 or pred.shape[:1] + pred.shape[2:] != target.shape:
        raise InputError(
            f"pred (n, K, T, D) and target (n, T, D) expected, got {tuple(pred.shape)}, {tuple(target.shape)}"
        )
    frame = torch.linalg.vector_norm(pred.to(torch.float64) - target.to(torch.float64)[:, None], dim=-1)  # (n, K, T)
    best = frame.mean(-1).min(1).indices
    return best, frame.gather(1, best[:, None, None].expand(-1, 1, frame.shape[-1]))[:, 0]


def _apd(err: torch.Tensor) -> torch.Tensor:
    """2/(K(K−1)) Σ_{k<l} ‖vec(Ŷ_k) − vec(Ŷ_l)‖ over all T·D values (not divided by T or J); 0 for K = 1."""
    b, k = err.shape[:2]
    if k == 1:
        # protocol: docs/protocols/stochastic.md#metrics — one sample has no pairs: APD 0.
        return err.new_zeros(b)
    # Samples 1 … K−1 relative to sample 0 (differences of errors are differences of samples): small
    # Gram entries, equal samples give exact zeros, and sample 0's distances are the norms.
    flat = err.flatten(2)
    x = flat[:, 1:] - flat[:, :1]  # (b, K − 1, T·D)
    h = (k - 1) // 2  # two halves: three products instead of one full Gram matrix (¾ of the work)
    first, second = x[:, :h], x[:, h:]
    g11, g22, g12 = first @ first.transpose(1, 2), second @ second.transpose(1, 2), first @ second.transpose(1, 2)
    s1, s2 = g11.diagonal(dim1=1, dim2=2), g22.diagonal(dim1=1, dim2=2)
    u1, u2 = (
        torch.triu_indices(h, h, 1, device=err.device),
        torch.triu_indices(k - 1 - h, k - 1 - h, 1, device=err.device),
    )
    dist_sq = torch.cat(  # (b, K(K−1)/2): to sample 0, within each half, across the halves
        [
            s1,
            s2,
            s1[:, u1[0]] + s1[:, u1[1]] - 2 * g11[:, u1[0], u1[1]],
            s2[:, u2[0]] + s2[:, u2[1]] - 2 * g22[:, u2[0], u2[1]],
            (s1[:, :, None] + s2[:, None] - 2 * g12).flatten(1),
        ],
        1,
    )
    return _sqrt_(dist_sq.clamp_min_(0)).mean(-1)


def _sqrt_(x: torch.Tensor) -> torch.Tensor:
    """``x.sqrt_()``; on the CPU through numpy, whose float64 square root is correctly rounded and ~1.6×
    faster than torch's (which is 1 ulp off for ~1 % of values, torch 2.13)."""
    if x.device.type == "cpu" and x.dtype == torch.float64 and x.is_contiguous():
        array = x.detach().numpy()
        np.sqrt(array, out=array)
        return x
    return x.sqrt_()


class StochasticScorer:
    """Per-window metrics of K-sample predictions fed in chunks of windows, in any order, each window once.

    ``targets`` (N, T, D): the true futures of all N windows, in window order (the order of ``sets``);
    they stay in memory on their device (the computation follows it) beside their
    :func:`augmented_futures` (float64; 207 MB for Human3.6M's 5,168 windows). ``motion``: also keep each
    window's motion curve for CMD (:func:`posecast.metrics.cmd.cmd`); ``best``: also each window's best sample by
    ADE and its error at each frame (:meth:`best_samples`). ``joint``, ``multimodal_joint``, ``budget``: see
    :func:`window_metrics`.
    """

    def __init__(
        self,
        targets,
        sets: MultimodalSets,
        *,
        joint: bool = True,
        multimodal_joint: bool = False,
        motion: bool = False,
        best: bool = False,
        budget: int = BUDGET,
    ):
        targets = torch.as_tensor(targets)
        if targets.ndim != 3 or targets.shape[-1] % 3 or targets.shape[1] < 1:
            raise InputError(f"targets must have shape (N, T, 3·J), got {tuple(targets.shape)}")
        if targets.shape[0] != sets.num_windows:
            raise InputError(f"targets hold {targets.shape[0]} windows, the multimodal sets {sets.num_windows}")
        if not all_finite(targets):
            raise InputError("targets hold NaN or Inf values")
        self.targets = targets if targets.is_floating_point() else targets.to(torch.float64)
        self.augmented = augmented_futures(self.targets)  # (T, N, D + 2)
        self.sets = sets
        self.joint, self.multimodal_joint = joint, multimodal_joint
        self.budget = budget
        self.num_samples: int | None = None
        names = METRICS + (JOINT_METRICS if joint else ()) + (MULTIMODAL_JOINT_METRICS if multimodal_joint else ())
        n, t = targets.shape[:2]
        self._values = {name: self.augmented.new_full((n,), float("nan")) for name in names}
        self._curves = self.augmented.new_full((n, t - 1), float("nan")) if motion else None
        self.best = best
        if best:
            self._best = (
                torch.zeros(n, dtype=torch.int64, device=targets.device),
                self.augmented.new_full((n, t), 0.0),
            )
        self._seen = torch.zeros(n, dtype=torch.bool)

    @property
    def num_windows(self) -> int:
        return self._seen.numel()

    @property
    def complete(self) -> bool:
        return bool(self._seen.all())

    def add(self, window_ids, pred) -> None:
        """Score ``pred`` (n, K, T, D) (float32 or float64; numpy or torch) of the windows ``window_ids`` (n,)."""
        ids = torch.as_tensor(np.asarray(window_ids), dtype=torch.int64).flatten()
        pred = torch.as_tensor(pred)
        self._check(ids, pred)
        if ids.numel() == 0:
            return
        pred = pred.to(self.targets.device)
        values = window_metrics(
            pred,
            ids,
            targets=self.targets,
            sets=self.sets,
            augmented=self.augmented,
            joint=self.joint,
            multimodal_joint=self.multimodal_joint,
            best=self.best,
            budget=self.budget,
        )
        dev = ids.to(self.targets.device)
        if self.best:
            self._best[0][dev], self._best[1][dev] = values.pop("best"), values.pop("best_frames")
        for name, value in values.items():
            self._values[name][dev] = value
        if self._curves is not None:
            step = max(1, self.budget // pred[0].numel())
            for begin in range(0, ids.numel(), step):
                self._curves[dev[begin : begin + step]] = motion_curves(pred[begin : begin + step])
        self._seen[ids] = True

    def _check(self, ids: torch.Tensor, pred: torch.Tensor) -> None:
        n, t, d = self.targets.shape
        if pred.ndim != 4 or pred.shape[0] != ids.numel() or tuple(pred.shape[2:]) != (t, d):
            raise InputError(
                f"predictions must have shape ({ids.numel()} windows, K, {t} frames, {d} values), "
                f"got {tuple(pred.shape)}"
            )
        if pred.shape[1] < 1 or (self.num_samples is not None and pred.shape[1] != self.num_samples):
            raise InputError(f"predictions hold {pred.shape[1]} samples a window, earlier ones {self.num_samples}")
        if ids.numel() and (int(ids.min()) < 0 or int(ids.max()) >= n):
            raise InputError(f"window ids must lie in [0, {n}), got {int(ids.min())}…{int(ids.max())}")
        if ids.unique().numel() != ids.numel() or bool(self._seen[ids].any()):
            raise InputError("a window was given twice: every window is scored once")
        if not pred.is_floating_point() or not all_finite(pred):
            raise InputError("predictions must be finite floating-point values")
        self.num_samples = pred.shape[1]

    def _require_complete(self) -> None:
        if not self.complete:
            missing = int((~self._seen).sum())
            raise InputError(f"{missing} of {self.num_windows} windows have no predictions yet")

    def per_window(self) -> dict[str, torch.Tensor]:
        """(N,) float64 of every metric, in window order (all windows must have been added)."""
        self._require_complete()
        return {name: value.clone() for name, value in self._values.items()}

    def motion_curves(self) -> torch.Tensor:
        """(N, T − 1) float64: each window's mean-over-samples motion curve (needs ``motion=True``)."""
        if self._curves is None:
            raise InputError("motion curves were not kept: make the scorer with motion=True")
        self._require_complete()
        return self._curves.clone()

    def best_samples(self) -> tuple[torch.Tensor, torch.Tensor]:
        """(N,) int64 each window's best sample by ADE, (N, T) float64 its error at each frame (needs ``best=True``)."""
        if not self.best:
            raise InputError("best samples were not kept: make the scorer with best=True")
        self._require_complete()
        return self._best[0].clone(), self._best[1].clone()

    def average(self, *, rule: str) -> Averaged:
        return average(self.per_window(), self.sets.sizes, rule=rule)


def score_chunks(
    chunks: Iterable, *, targets, sets: MultimodalSets, multimodal_joint: bool = False, motion: bool = False
) -> StochasticScorer:
    """A :class:`StochasticScorer` fed every ``(window_ids, pred)`` of ``chunks`` (an iterator: one chunk
    in memory at a time)."""
    scorer = StochasticScorer(targets, sets, multimodal_joint=multimodal_joint, motion=motion)
    for ids, pred in chunks:
        scorer.add(ids, pred)
    return scorer
