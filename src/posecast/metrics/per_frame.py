"""All per-frame metrics of one evaluation batch, from local rotations of the major joints."""

from __future__ import annotations

import torch

from posecast.errors import InputError, all_finite
from posecast.metrics.euler import euler_error_from_difference
from posecast.metrics.kinematic import PCK_THRESHOLDS, pck, positional_error
from posecast.rotations import geodesic_angle, project_to_rotation, rotmat_to_euler_martinez
from posecast.skeleton import Skeleton

__all__ = ["per_frame_metrics", "full_rotations", "EULER_BATCH"]

#: SPL's evaluation scores consecutive batches of this many samples, each with its own Euler mask.
EULER_BATCH = 256


def full_rotations(rot: torch.Tensor, skeleton: Skeleton) -> torch.Tensor:
    """(N, T, K or J, 3, 3) → (N, T, J, 3, 3): non-major joints and the root set to the identity (SPEC §3)."""
    if rot.shape[-3] == skeleton.num_major:
        full = skeleton.full_from_major(rot)
    elif rot.shape[-3] == skeleton.num_joints:
        full = skeleton.full_from_major(rot[..., list(skeleton.major_joints), :, :])
    else:
        raise InputError(
            f"skeleton {skeleton.name!r} has {skeleton.num_major} major of {skeleton.num_joints} joints, "
            f"got {rot.shape[-3]} joints"
        )
    # protocol: SPEC §3 — for every metric the root rotation is the identity.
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


def _score_batch(plan, pred, target, parts, euler_prefixes, thresholds, *, piece: int = 16) -> None:
    """Metrics of one batch of samples (one Euler mask), written into the ``parts`` views of the results.

    The rotations go ``piece`` samples at a time (a few MB a tensor), so the temporaries stay
    small whatever the batch; only the Euler angles of the whole batch are kept, for its mask.
    """
    n, t = pred.shape[:2]
    k = plan.skeleton.num_major
    d_e = torch.empty(n, t, 3 * k, dtype=torch.float64, device=pred.device)  # pred − target, piece by piece
    g_e = torch.empty_like(d_e)
    for begin in range(0, n, piece):
        # protocol: SPEC §4 — predictions (not targets) are projected to the nearest rotation first.
        p = plan.major_locals(project_to_rotation(plan.take_major(pred[begin : begin + piece]).to(torch.float64)))
        g = plan.major_locals(plan.take_major(target[begin : begin + piece]).to(torch.float64))
        # Euler angles of the major joints: the others are identities, whose dimensions the mask drops.
        g_e[begin : begin + piece] = rotmat_to_euler_martinez(g).flatten(2)  # (b, T, K·3)
        d_e[begin : begin + piece] = rotmat_to_euler_martinez(p).flatten(2) - g_e[begin : begin + piece]
        p_glob, g_glob = plan.globals(p), plan.globals(g)  # (b, T, K, 3, 3)
        parts["joint_angle"][begin : begin + piece] = geodesic_angle(p_glob, g_glob).mean(-1)
        dist = (plan.positions(p_glob) - plan.positions(g_glob)).norm(dim=-1)  # (b, T, K)
        parts["positional"][begin : begin + piece] = positional_error(dist)
        parts["pck"][begin : begin + piece] = pck(dist, thresholds)
    parts["euler"][:] = euler_error_from_difference(d_e, g_e)
    for frames in euler_prefixes:
        parts[f"euler@{frames}"][:] = euler_error_from_difference(d_e[:, :frames], g_e[:, :frames])


class _MajorTree:
    """Global rotations and positions of the major joints alone, for the metrics.

    The protocol sets every other joint's local rotation (and the root's) to the identity
    (SPEC §3), so a major joint's global rotation is its nearest major ancestor's composed with
    its own local one, and a bone below a non-major joint is turned by that joint's nearest major
    ancestor. Products with an identity are exact in floating point: the values equal those of
    the full tree (:func:`full_rotations`, ``local_to_global``, ``positions_from_global``), with
    about K/J of the work.
    """

    def __init__(self, skeleton: Skeleton):
        self.skeleton = skeleton
        major, parents = list(skeleton.major_joints), skeleton.parents
        slot = {j: k for k, j in enumerate(major)}
        self.major = major
        self.root_slot = slot.get(0)  # protocol: SPEC §3 — the root rotation is the identity
        # rotation levels: major joints by depth in the tree of nearest major ancestors
        mparents = skeleton.major_parents
        depth = []
        for k in range(len(major)):
            d, p = 0, mparents[k]
            while p >= 0:
                d, p = d + 1, mparents[p]
            depth.append(d)
        self.rot_levels = [[k for k in range(len(major)) if depth[k] == d] for d in range(max(depth, default=-1) + 1)]
        self.rot_parents = mparents

        def source(j: int) -> int:  # slot whose global rotation joint j has; -1: the identity
            while j >= 0 and j not in slot:
                j = parents[j]
            return slot.get(j, -1) if j >= 0 else -1

        # position joints: the major joints and their ancestors, level by level as the full tree
        needed = set()
        for j in major:
            while j >= 0 and j not in needed:
                needed.add(j)
                j = parents[j]
        self.pos_levels = [[j for j in level if j in needed] for level in skeleton.levels]
        self.pos_joints = [j for level in self.pos_levels for j in level]
        self.bone_source = [source(parents[j]) if parents[j] >= 0 else -1 for j in self.pos_joints]
        order = {j: i for i, j in enumerate(self.pos_joints)}
        self.pos_parent = [order.get(parents[j], -1) for j in self.pos_joints]
        self.major_in_pos = [order[j] for j in major]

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

    def major_locals(self, rot: torch.Tensor) -> torch.Tensor:
        """The root's rotation (when it is a major joint) set to the identity (SPEC §3)."""
        if self.root_slot is None:
            return rot
        rot = rot.clone()
        rot[..., self.root_slot, :, :] = torch.eye(3, dtype=rot.dtype, device=rot.device)
        return rot

    def globals(self, local: torch.Tensor) -> torch.Tensor:
        """(..., K, 3, 3) local → global rotations of the major joints.

        One product a joint on views of its slice: about twice as fast as gathering each depth
        level through advanced indexing, with the same values.
        """
        joints = local.unbind(-3)
        right = self.skeleton.composition == "right"
        out: list[torch.Tensor | None] = [None] * len(joints)
        for level in self.rot_levels:
            for k in level:
                p = self.rot_parents[k]
                out[k] = joints[k] if p < 0 else (out[p] @ joints[k] if right else joints[k] @ out[p])
        return torch.stack(out, dim=-3)

    def positions(self, glob: torch.Tensor) -> torch.Tensor:
        """(..., K, 3, 3) global rotations of the major joints → (..., K, 3) their positions, root at the origin."""
        rotations = glob.unbind(-3)
        offsets = self.skeleton.offsets_tensor(glob)  # (J, 3)
        right = self.skeleton.composition == "right"
        positions: list[torch.Tensor | None] = []  # by position joint; None: the origin
        for i, j in enumerate(self.pos_joints):
            parent, source = self.pos_parent[i], self.bone_source[i]
            if parent < 0:
                positions.append(None)  # a root stays at the origin
                continue
            if source < 0:  # below joints whose rotations are all identities
                bone = offsets[j]
            else:
                bone = rotations[source] @ offsets[j] if right else offsets[j] @ rotations[source]
            positions.append(bone if positions[parent] is None else positions[parent] + bone)
        shape = (*glob.shape[:-3], 3)
        return torch.stack(
            [glob.new_zeros(shape) if positions[i] is None else positions[i].expand(shape) for i in self.major_in_pos],
            dim=-2,
        )
