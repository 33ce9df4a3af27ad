"""CMD, the cumulative motion distribution distance of BeLFusion (Barquero et al., ICCV 2023).

The motion curve of a window averages, over its K samples and J joints, how far each joint moves between
consecutive predicted frames; the curves of a class (the window's action, suffix stripped) are averaged
and compared frame by frame with the class's mean motion μ_c, early frames weighted most:

    CMD_c = Σ_{t=1}^{T−1} (T − t) · |M^c(t) − μ_c|,    CMD = Σ_c (n_c / N) · CMD_c.

μ_c is a constant of the dataset: BeLFusion's for Human3.6M (:data:`H36M_CMD_CONSTANTS`); for HumanEva-I
none is published, and :data:`HUMANEVA_CMD_CONSTANTS` are posecast's own (:func:`cmd_constants`).
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence

import torch

from posecast.errors import InputError, did_you_mean

__all__ = [
    "H36M_ACTIONS",
    "H36M_CMD_CONSTANTS",
    "HUMANEVA_ACTIONS",
    "HUMANEVA_CMD_CONSTANTS",
    "action_class",
    "action_classes",
    "motion_curves",
    "cmd",
    "cmd_constants",
]

# protocol: docs/protocols/stochastic.md#cmd-and-fid-human36m — BeLFusion's class order (data_loader/h36m.py) and its
# per-class mean motions (metres per frame at 50 Hz, 16 root-relative joints), in that order.
H36M_ACTIONS = (
    "Directions",
    "Discussion",
    "Eating",
    "Greeting",
    "Phoning",
    "Posing",
    "Purchases",
    "Sitting",
    "SittingDown",
    "Smoking",
    "Photo",
    "Waiting",
    "Walking",
    "WalkDog",
    "WalkTogether",
)
H36M_CMD_CONSTANTS = (
    0.004533339312024582,
    0.005071772030221925,
    0.003968115058494981,
    0.00592599384929542,
    0.003590651675618232,
    0.004194935839372698,
    0.005625120976387903,
    0.0024796492124910586,
    0.0035406092427418797,
    0.003602172245980421,
    0.004347639393585013,
    0.004222595821256223,
    0.007537553520400006,
    0.007066049169369122,
    0.006754175094952483,
)
# protocol: docs/protocols/stochastic.md#cmd-and-fid-human36m — posecast's own constants (none are published): the
# cmd_constants of the training windows of humaneva-dlow (Train/S1–S3 without the two excluded chunks,
# DLow's start rule: 181 windows × 60 frames at 60 Hz, 14 joints; 61 / 43 / 29 / 29 / 19 windows a class),
# metres per frame, recomputed from the file in the tests.
HUMANEVA_ACTIONS = ("Walking", "Jog", "ThrowCatch", "Gestures", "Box")
HUMANEVA_CMD_CONSTANTS = (
    0.006592902174840945,
    0.01123354726945058,
    0.0036080809598324965,
    0.0019323506069790313,
    0.010496912965287479,
)


def action_class(sequence: str, classes: Sequence[str] = H36M_ACTIONS) -> int:
    """The class index of a sequence name: its action with any suffix removed (``"Walking 1"`` → Walking,
    ``"WalkDog"`` → WalkDog, ``"Box 1 chunk2"`` → Box)."""
    # protocol: docs/protocols/stochastic.md#cmd-and-fid-human36m — BeLFusion keeps the name up to the first space.
    action = sequence.split(" ")[0]
    try:
        return list(classes).index(action)
    except ValueError:
        raise InputError(
            f"sequence {sequence!r}: action {action!r} is no CMD class{did_you_mean(action, classes)}; "
            f"expected one of {', '.join(classes)}"
        ) from None


def action_classes(sequences: Iterable[str], classes: Sequence[str] = H36M_ACTIONS) -> torch.Tensor:
    """(N,) int64 class indices of the windows' sequence names (see :func:`action_class`)."""
    return torch.tensor([action_class(name, classes) for name in sequences], dtype=torch.int64)


def motion_curves(pred) -> torch.Tensor:
    """(n, K, T, D) → (n, T − 1) float64: m(t) = (1/K) Σ_k (1/J) Σ_j ‖p̂_{k,t,j} − p̂_{k,t−1,j}‖, t inside the
    predicted frames (the last observed frame does not count), J = D / 3."""
    pred = torch.as_tensor(pred)
    if pred.ndim != 4 or pred.shape[-1] % 3 or pred.shape[2] < 2:
        raise InputError(f"predictions must have shape (n, K, T ≥ 2, 3·J), got {tuple(pred.shape)}")
    n, k, t, d = pred.shape
    pred = pred.to(torch.float64)
    step = (pred[:, :, 1:] - pred[:, :, :-1]).view(n, k, t - 1, d // 3, 3)
    # protocol: docs/protocols/stochastic.md#cmd-and-fid-human36m — per-joint displacement, mean over joints and
    # samples.
    return torch.linalg.vector_norm(step, dim=-1).mean((1, 3))


def cmd(curves, classes, *, constants: Sequence[float] = H36M_CMD_CONSTANTS) -> float:
    """CMD of the windows' motion curves ``curves`` (N, T − 1) with class indices ``classes`` (N,), against
    the per-class mean motions ``constants`` (C,). Classes without a window do not count (n_c = 0)."""
    curves = torch.as_tensor(curves, dtype=torch.float64)
    classes = torch.as_tensor(classes, dtype=torch.int64, device=curves.device)
    ref = torch.as_tensor(constants, dtype=torch.float64, device=curves.device)
    if curves.ndim != 2 or classes.shape != curves.shape[:1]:
        raise InputError(
            f"curves (N, T − 1) and classes (N,) expected, got {tuple(curves.shape)}, {tuple(classes.shape)}"
        )
    if classes.numel() and (int(classes.min()) < 0 or int(classes.max()) >= ref.numel()):
        raise InputError(f"class indices must lie in [0, {ref.numel()}), got {int(classes.min())}…{int(classes.max())}")
    n, steps = curves.shape
    count = torch.bincount(classes, minlength=ref.numel()).to(torch.float64)  # (C,)
    per_class = torch.zeros(ref.numel(), steps, dtype=torch.float64, device=curves.device)
    per_class.index_add_(0, classes, curves)
    present = count > 0
    mean = per_class[present] / count[present, None]  # (C', T − 1): M^c(t)
    weight = torch.arange(steps, 0, -1, dtype=torch.float64, device=curves.device)  # T − t for t = 1 … T − 1
    per_class_cmd = ((mean - ref[present, None]).abs() * weight).sum(-1)  # (C',)
    return float((per_class_cmd * count[present]).sum() / n)


def cmd_constants(futures, classes, *, num_classes: int) -> torch.Tensor:
    """(C,) float64 mean motions of true futures ``futures`` (N, T, D) by class ``classes`` (N,): per class,
    the mean over its windows of the per-joint displacement between consecutive frames, averaged over
    frames and joints. That is the definition of BeLFusion's constants: its repository hard-codes them
    without saying from which windows; code derived from it computes them so from ground-truth futures
    (of the test windows). posecast's own (HumanEva-I) come from the training windows. A class without a
    window is NaN."""
    futures = torch.as_tensor(futures)
    if futures.ndim != 3:
        raise InputError(f"futures must have shape (N, T, 3·J), got {tuple(futures.shape)}")
    per_window = motion_curves(futures[:, None]).mean(-1)  # (N,)
    classes = torch.as_tensor(classes, dtype=torch.int64, device=per_window.device)
    total = torch.zeros(num_classes, dtype=torch.float64, device=per_window.device).index_add_(0, classes, per_window)
    count = torch.bincount(classes, minlength=num_classes).to(torch.float64)
    return total / count
