"""All per-frame metrics of one evaluation batch, from local rotations of the major joints."""

from __future__ import annotations

import numpy as np
import torch

from posecast.errors import InputError, all_finite
from posecast.metrics.euler import euler_error_from_difference
from posecast.metrics.kinematic import PCK_THRESHOLDS, pck, positional_error
from posecast.rotations.protocol import euler_martinez_components, geodesic_angle_components, project_components
from posecast.skeleton import Skeleton

__all__ = ["per_frame_metrics", "full_rotations", "EULER_BATCH"]

#: SPL's evaluation scores consecutive batches of this many samples, each with its own Euler mask.
EULER_BATCH = 256
#: samples a piece of a batch holds per torch thread (benchmarks/RESULTS.md, issue #14 D)
PIECE = 16


def full_rotations(rot: torch.Tensor, skeleton: Skeleton) -> torch.Tensor:
    """(N, T, K or J, 3, 3) → (N, T, J, 3, 3): non-major joints and the root set to the identity."""
    if rot.shape[-3] == skeleton.num_major:
        full = skeleton.full_from_major(rot)
    elif rot.shape[-3] == skeleton.num_joints:
        full = skeleton.full_from_major(rot[..., list(skeleton.major_joints), :, :])
    else:
        raise InputError(
            f"skeleton {skeleton.name!r} has {skeleton.num_major} major of {skeleton.num_joints} joints, "
            f"got {rot.shape[-3]} joints"
        )
    # protocol: docs/protocols/rotation.md#the-metrics — for every metric the root rotation is the identity.
    full[..., 0, :, :] = torch.eye(3, dtype=full.dtype, device=full.device)
    return full


def per_frame_metrics(
    pred: torch.Tensor,
    target: torch.Tensor,
    skeleton: Skeleton,
    *,
    euler_batch: int | None = EULER_BATCH,
    euler_prefixes: tuple[int, ...] = (),
    thresholds=PCK_THRESHOLDS,
) -> dict[str, torch.Tensor]:
    """Per-sample, per-frame metrics.

    Args:
        pred, target: (N, T, K, 3, 3) local rotation matrices of the major joints (or all J joints;
            non-major ones are then replaced by the identity), un-normalized; float32 or float64
            (computed in float64, one batch at a time).
        euler_batch: samples per Euler-mask batch (256 in the AMASS protocol; None: one batch).
        euler_prefixes: frame counts t for which the Euler error is also computed as if only the
            first t frames had been predicted (the mask then spans those frames only); returned
            as ``euler@t`` (N, t).
    Returns:
        ``euler``, ``joint_angle``, ``positional``: (N, T) float64; ``pck``: (N, T, R) float32.
    """
    if pred.shape != target.shape:
        raise InputError(f"pred {tuple(pred.shape)} and target {tuple(target.shape)} differ in shape")
    if not (all_finite(pred) and all_finite(target)):
        raise InputError("pred or target holds NaN or Inf values")
    chunk = euler_batch or max(pred.shape[0], 1)
    names = ["euler", "joint_angle", "positional", "pck", *(f"euler@{t}" for t in euler_prefixes)]
    n, t = pred.shape[:2]
    # Written in place, batch by batch: no list of small results between the large temporaries
    # (that interleaving fragments the heap and grew the process by tens of MB).
    where = {"device": pred.device}
    out = {name: torch.empty(n, t, dtype=torch.float64, **where) for name in ("euler", "joint_angle", "positional")}
    out["pck"] = torch.empty(n, t, len(thresholds), dtype=torch.float32, **where)
    out.update({f"euler@{p}": torch.empty(n, min(p, t), dtype=torch.float64, **where) for p in euler_prefixes})
    plan = _MajorTree(skeleton)
    # Batches keep memory bounded and carry the protocol's per-batch Euler mask. Each batch is
    # cast to float64 on its own (exact from float32), so a float32 input is never copied whole.
    for begin in range(0, pred.shape[0], chunk):
        rows = slice(begin, begin + chunk)
        _score_batch(
            plan,
            pred[rows],
            target[rows],
            {name: values[rows] for name, values in out.items()},
            euler_prefixes,
            thresholds,
        )
    return {name: out[name] for name in names}


def _score_batch(plan, pred, target, parts, euler_prefixes, thresholds) -> None:
    """Metrics of one batch of samples (one Euler mask), written into the ``parts`` views of the results.

    The rotations go a few samples at a time (:data:`PIECE` a thread), so the temporaries stay
    small whatever the batch; only the Euler angles of the whole batch are kept, for its mask.
    """
    n, t = pred.shape[:2]
    k = plan.skeleton.num_major
    # 16 samples a thread: few MB a tensor; with fewer, each op's threads wait on each other more than they work
    piece = PIECE * max(1, min(torch.get_num_threads(), 4))
    d_e = torch.empty(n, t, 3 * k, dtype=torch.float64, device=pred.device)  # pred − target, piece by piece
    g_e = torch.empty_like(d_e)
    for begin in range(0, n, piece):
        rows = slice(begin, begin + piece)
        b = len(range(n)[rows])
        # protocol: docs/protocols/rotation.md#the-metrics — predictions (not targets) are projected to the
        # nearest rotation first.
        p = plan.components(pred[rows])
        p = plan.identity_root(project_components(p.reshape(9, -1)).view(p.shape))
        g = plan.identity_root(plan.components(target[rows]))
        # Euler angles of the major joints: the others are identities, whose dimensions the mask drops.
        g_e[rows] = plan.by_frame(euler_martinez_components(g), b, t)  # (b, T, K·3)
        d_e[rows] = plan.by_frame(euler_martinez_components(p), b, t) - g_e[rows]
        p_glob, g_glob = plan.globals(p), plan.globals(g)  # (3, 3, K, M)
        parts["joint_angle"][rows] = geodesic_angle_components(p_glob, g_glob).mean(0).view(b, t)
        dist = plan.position_distances(p_glob, g_glob).T.reshape(b, t, k)  # (b, T, K)
        parts["positional"][rows] = positional_error(dist)
        parts["pck"][rows] = pck(dist, thresholds)
    parts["euler"][:] = euler_error_from_difference(d_e, g_e)
    for frames in euler_prefixes:
        parts[f"euler@{frames}"][:] = euler_error_from_difference(d_e[:, :frames], g_e[:, :frames])


class _MajorTree:
    """Global rotations and positions of the major joints alone, for the metrics.

    The protocol sets every other joint's local rotation (and the root's) to the identity
    (docs/skeletons.md#composition-and-forward-kinematics), so a major joint's global rotation is its nearest major
    ancestor's composed with its own local one, and a bone below a non-major joint is turned by that joint's nearest
    major ancestor. The values equal those of the full tree (:func:`full_rotations`, ``local_to_global``,
    ``positions_from_global``) with about K/J of the work.

    Rotations are held component-first, (3, 3, K, M) for M = samples × frames: each entry of the
    3×3 blocks is one contiguous vector, so a tree level's products are two vector operations
    instead of many tiny matrix products.
    """

    def __init__(self, skeleton: Skeleton):
        self.skeleton = skeleton
        self.right = skeleton.composition == "right"
        major, parents = list(skeleton.major_joints), skeleton.parents
        self.major = major
        # rotation levels: major joints by depth in the tree of nearest major ancestors
        mparents = skeleton.major_parents
        depth = []
        for k in range(len(major)):
            d, p = 0, mparents[k]
            while p >= 0:
                d, p = d + 1, mparents[p]
            depth.append(d)
        # slots in level order: slot s holds major joint order[s]; a level is the slice of its slots
        order = sorted(range(len(major)), key=lambda k: depth[k])
        slot_of = {k: s for s, k in enumerate(order)}
        self.order = torch.tensor(order)
        self.rot_levels = []
        for d in range(max(depth, default=-1) + 1):
            slots = [slot_of[k] for k in order if depth[k] == d]
            level = slice(slots[0], slots[-1] + 1)
            ups = None if d == 0 else torch.tensor([slot_of[mparents[order[s]]] for s in slots])
            self.rot_levels.append((level, ups))

        slot = {major[k]: s for s, k in enumerate(order)}  # joint → its slot
        self.root_slot = slot.get(0)  # protocol: docs/protocols/rotation.md#the-metrics — the root is the identity

        def source(j: int) -> int:  # slot whose global rotation joint j's bone turns with; -1: the identity
            while j >= 0 and j not in slot:
                j = parents[j]
            return slot.get(j, -1) if j >= 0 else -1

        # A major joint's position is the sum of the bones on its path from the root. Bones turned
        # by an identity are the same in prediction and truth, so a position *difference* is the
        # sum of the differences of the turned bones alone: path (K, B) @ bone differences (B, M).
        bones = sorted({j for m in major for j in _path(m, parents) if source(parents[j]) >= 0})
        self.bone_source = torch.tensor([source(parents[j]) for j in bones], dtype=torch.long)
        self.bone_offsets = torch.tensor(np.asarray(skeleton.offsets)[bones].T.copy(), dtype=torch.float64)  # (3, B)
        self.paths = torch.tensor(
            [[float(j in _path(major[k], parents)) for j in bones] for k in order], dtype=torch.float64
        )

    def take_major(self, rot: torch.Tensor) -> torch.Tensor:
        """(..., K or J, 3, 3) → (..., K, 3, 3) the major joints' rotations."""
        skeleton = self.skeleton
        if rot.shape[-3] == skeleton.num_major:
            return rot
        if rot.shape[-3] == skeleton.num_joints:
            return rot[..., self.major, :, :]
        raise InputError(
            f"skeleton {skeleton.name!r} has {skeleton.num_major} major of {skeleton.num_joints} joints, "
            f"got {rot.shape[-3]} joints"
        )

    def components(self, rot: torch.Tensor) -> torch.Tensor:
        """(b, T, K or J, 3, 3) → (3, 3, K, b·T) float64 of the major joints in slot (level) order, a new tensor.

        The metrics are sums over joints, so the order of the slots changes none of them."""
        major = self.take_major(rot).index_select(-3, self.order.to(rot.device)).permute(3, 4, 2, 0, 1)
        out = torch.empty(major.shape, dtype=torch.float64, device=rot.device)
        return out.copy_(major).flatten(3)

    @staticmethod
    def by_frame(values: torch.Tensor, b: int, t: int) -> torch.Tensor:
        """(3, K, b·T) per-joint triples → (b, T, K·3), joint-major as the Euler mask's dimensions."""
        return values.permute(2, 1, 0).reshape(b, t, -1)

    def identity_root(self, rot: torch.Tensor) -> torch.Tensor:
        """The root's rotation (when it is a major joint) set to the identity, in place."""
        if self.root_slot is not None:
            rot[:, :, self.root_slot] = 0.0
            rot[0, 0, self.root_slot] = rot[1, 1, self.root_slot] = rot[2, 2, self.root_slot] = 1.0
        return rot

    def globals(self, local: torch.Tensor) -> torch.Tensor:
        """(3, 3, K, M) local → global rotations of the major joints, one tree level at a time.

        The slots are in level order (:meth:`components`), so each level is a slice; its product
        is three multiply-adds of (3, 3, n, M) vectors, written in place.
        """
        out = torch.empty_like(local)
        for level, parents in self.rot_levels:
            if parents is None:
                out[:, :, level] = local[:, :, level]
                continue
            glob, own, dest = out.index_select(2, parents), local[:, :, level], out[:, :, level]
            # right: G = G_parent @ R, G[i, j] = Σ_l G_parent[i, l] R[l, j]; left: G = R @ G_parent
            first, second = (glob, own) if self.right else (own, glob)
            torch.mul(first[:, 0:1], second[0:1], out=dest)
            dest.addcmul_(first[:, 1:2], second[1:2]).addcmul_(first[:, 2:3], second[2:3])
        return out

    def position_distances(self, pred_glob: torch.Tensor, target_glob: torch.Tensor) -> torch.Tensor:
        """(3, 3, K, M) global rotations of prediction and truth → (K, M) distances of the major joints' positions."""
        turned = (pred_glob - target_glob).index_select(2, self.bone_source)  # (3, 3, B, M)
        offsets = self.bone_offsets.to(turned)
        if self.right:  # bone = G_parent @ offset
            bones = (turned * offsets[None, :, :, None]).sum(1)
        else:  # bone = offsetᵀ @ G_parent (row vectors)
            bones = (turned * offsets[:, None, :, None]).sum(0)
        diff = self.paths.to(bones) @ bones  # (3, K, M)
        return diff.square().sum(0).sqrt()


def _path(j: int, parents) -> list[int]:
    """Joint ``j`` and its ancestors, the root excluded (it has no bone)."""
    path = []
    while parents[j] >= 0:
        path.append(j)
        j = parents[j]
    return path
