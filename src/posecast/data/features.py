"""The one helper pair between per-joint rotations and the flat network vector.

``to_features``   (B, T, J, 3) exp-maps of every joint → (B, T, K·D) over the K modelled joints.
``from_features`` (B, T, K·D) → (B, T, K, 3, 3) local rotation matrices of the major joints.
``features_to_positions`` (B, T, K·D) → (B, T, P, 3) positions in mm of the position joints.
``positions_to_features`` (B, T, J, 3) joint positions in metres (a positions store's) → (B, T, P·3) ``xyz``.
``pose_features`` a store's poses, exp-maps or positions (``MotionStore.pose_values``) → the network's features.
D is 9 (``rotmat``, row-major), 4 (``quat``, w first), 3 (``expmap``) or 3 (``xyz``: positions in
**metres**, root at the origin, of ``Skeleton.position_joints``, the input siMLPe and the 3D-joint
papers use: docs/representations.md#the-representations). The modelled joints are the major joints for
rotations, the position joints for ``xyz``. Any leading shape works in place of B; the time axis is the one
before the joints.

The dataset's flat rows (Martinez's 99 H3.6M columns, the CMU 117) are read by :mod:`posecast.data.rows`.
"""

from __future__ import annotations

import torch

from posecast.rotations import convert, expmap_to_rotmat, quat_continuous, quat_normalize, quat_to_rotmat
from posecast.skeleton import REPRESENTATIONS, Skeleton, get_skeleton

__all__ = [
    "REPRESENTATIONS",
    "feature_size",
    "to_features",
    "from_features",
    "features_to_positions",
    "expmap_positions_mm",
    "positions_to_features",
    "pose_features",
]

_MM_PER_METRE = 1000.0


def _skeleton(skeleton: Skeleton | str) -> Skeleton:
    return get_skeleton(skeleton) if isinstance(skeleton, str) else skeleton


def _rep_size(rep: str) -> int:
    if rep not in REPRESENTATIONS:
        raise ValueError(f"unknown representation {rep!r}; expected one of {sorted(REPRESENTATIONS)}")
    return REPRESENTATIONS[rep]


def feature_size(skeleton: Skeleton | str, rep: str) -> int:
    """K·D: values a frame of the flat network vector."""
    return len(_skeleton(skeleton).modelled_joints(rep)) * _rep_size(rep)


def to_features(expmap: torch.Tensor, skeleton: Skeleton | str, rep: str) -> torch.Tensor:
    """(..., T, J, 3) local exp-maps of all joints → (..., T, K·D) of the major joints in ``rep``.

    ``expmap`` passes through unchanged (Martinez's models read the raw exp-maps); quaternions
    are made sign-continuous along T (docs/representations.md#the-representations), so a sequence must be given whole,
    not frame by frame.
    """
    skel = _skeleton(skeleton)
    _rep_size(rep)  # an unknown representation fails here
    expmap = torch.as_tensor(expmap)
    if expmap.dim() < 3 or expmap.shape[-1] != 3 or expmap.shape[-2] != skel.num_joints:
        raise ValueError(
            f"expected (..., T, {skel.num_joints}, 3) exp-maps for skeleton {skel.name!r}, got {tuple(expmap.shape)}"
        )
    if rep == "xyz":  # each distinct frame once (expmap_positions_mm), expanded after the joints are picked
        distinct, back = _distinct_frames(expmap.reshape(-1, *expmap.shape[-2:]))
        positions = skel.expmap_positions_mm(distinct.to(torch.float64))  # (F', J, 3) mm
        metres = (positions[:, list(skel.position_joints)] / _MM_PER_METRE).to(expmap.dtype).flatten(-2)
        return metres[back].reshape(*expmap.shape[:-2], -1)
    major = expmap[..., list(skel.major_joints), :]  # (..., T, K, 3)
    x = convert(major, "expmap", rep)  # (..., T, K, D)
    if rep == "quat":
        # protocol: docs/representations.md#the-representations — sign-continuous along time
        x = quat_continuous(x, dim=-3)
    return x.flatten(-2)


def expmap_positions_mm(expmap, skeleton: Skeleton) -> torch.Tensor:
    """(..., J, 3) local exp-maps → (..., J, 3) float64 positions in mm (``Skeleton.positions_mm``).

    Each distinct frame is computed once: a protocol's windows overlap (h36m-3d-256's 211k seed and
    target frames hold 28k distinct ones), and a frame's positions depend on that frame alone, so
    the values equal the frame-by-frame ones exactly.
    """
    expmap = torch.as_tensor(expmap)
    distinct, back = _distinct_frames(expmap.reshape(-1, *expmap.shape[-2:]))
    positions = skeleton.expmap_positions_mm(distinct.to(torch.float64))  # (F', J, 3)
    del distinct
    return positions[back].reshape(*expmap.shape[:-2], *positions.shape[-2:])


def _distinct_frames(frames: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """(F, ...) frames → the distinct ones (F', ...) and ``back`` (F,) with ``frames == distinct[back]``.

    Only one key a frame is sorted (:func:`_frame_keys`; exact ``torch.unique(dim=0)`` sorts whole
    frames, 3–5× slower). Equal frames get equal keys; frames that differ but share a key fail the
    check that every frame equals its key's representative, and then the exact ``torch.unique`` decides.
    """
    flat = frames.reshape(len(frames), -1)
    if len(flat) == 0:
        return frames, torch.zeros(0, dtype=torch.long, device=frames.device)
    unique_keys, back = torch.unique(_frame_keys(flat), return_inverse=True)
    first = torch.empty(len(unique_keys), dtype=torch.long, device=flat.device)
    first.scatter_(0, back, torch.arange(len(back), device=flat.device))  # one frame of each key
    distinct = flat[first]
    pieces = zip(back.split(_PIECE), flat.split(_PIECE))
    if not all(torch.equal(distinct[b], f) for b, f in pieces):  # two different frames with one key
        distinct, back = torch.unique(flat, dim=0, return_inverse=True)
    return distinct.reshape(-1, *frames.shape[1:]), back


def _frame_keys(flat: torch.Tensor) -> torch.Tensor:
    """(F, D) → (F,) float64: each frame's dot product with a fixed random vector, in pieces (no float64 copy)."""
    weights = torch.randn(flat.shape[1], generator=torch.Generator().manual_seed(0), dtype=torch.float64)
    weights = weights.to(flat.device)
    return torch.cat([piece.to(torch.float64) @ weights for piece in flat.split(_PIECE)])


_PIECE = 8192  # frames at a time in the key and the check: small float64 copies


def from_features(x: torch.Tensor, skeleton: Skeleton | str, rep: str) -> torch.Tensor:
    """(..., K·D) flat features → (..., K, 3, 3) local rotation matrices of the major joints.

    Quaternions are normalized first; rotation matrices are returned as predicted, not projected
    (the metrics project predictions by SVD themselves, docs/protocols/rotation.md#the-metrics).
    """
    skel = _skeleton(skeleton)
    d = _rep_size(rep)
    if rep == "xyz":
        raise ValueError("xyz features are positions, not rotations: use features_to_positions")
    if x.shape[-1] != skel.num_major * d:
        raise ValueError(f"expected {skel.num_major} × {d} = {skel.num_major * d} features ({rep}), got {x.shape[-1]}")
    per_joint = x.reshape(*x.shape[:-1], skel.num_major, d)  # (..., K, D)
    if rep == "rotmat":
        return per_joint.reshape(*per_joint.shape[:-1], 3, 3)
    if rep == "quat":
        return quat_to_rotmat(quat_normalize(per_joint))
    return expmap_to_rotmat(per_joint)


def features_to_positions(x: torch.Tensor, skeleton: Skeleton | str, rep: str) -> torch.Tensor:
    """(..., K·D) flat features → (..., P, 3) positions in mm of ``skeleton.position_joints``.

    ``xyz`` features are metres already; rotations go through forward kinematics with the other
    joints at the identity and the root rotation removed (docs/protocols/mpjpe.md#positions: a rotation model's
    predictions become positions by the same FK as the ground truth).
    """
    skel = _skeleton(skeleton)
    if rep == "xyz":
        if x.shape[-1] != len(skel.position_joints) * 3:
            raise ValueError(f"expected {len(skel.position_joints)} × 3 xyz features, got {x.shape[-1]}")
        return x.unflatten(-1, (-1, 3)) * _MM_PER_METRE
    local = skel.full_from_major(from_features(x, skel, rep).to(torch.float64))  # (..., J, 3, 3)
    return skel.positions_mm(local)[..., list(skel.position_joints), :]


def positions_to_features(positions, skeleton: Skeleton | str) -> torch.Tensor:
    """(..., T, J, 3) joint positions in metres of every joint (a positions store's, world frame) → (..., T, P·3)
    ``xyz`` features: the root subtracted from every joint, the ``position_joints`` kept (every joint but the
    root), flattened joint-major ``[x1, y1, z1, x2, …]``, metres, in the input's dtype.
    """
    # protocol: docs/protocols/stochastic.md#root-and-pose-vector — root-relative, root dropped, orientation kept
    skel = _skeleton(skeleton)
    positions = torch.as_tensor(positions)
    if positions.dim() < 3 or positions.shape[-1] != 3 or positions.shape[-2] != skel.num_joints:
        raise ValueError(
            f"expected (..., T, {skel.num_joints}, 3) joint positions for skeleton {skel.name!r}, "
            f"got {tuple(positions.shape)}"
        )
    root = skel.parents.index(-1)
    relative = positions[..., list(skel.position_joints), :] - positions[..., root : root + 1, :]
    return relative.flatten(-2)


def pose_features(poses, skeleton: Skeleton | str, rep: str, *, values: str = "expmap") -> torch.Tensor:
    """A store's poses (..., T, J, 3) → the flat features (..., T, K·D) in ``rep``: exp-maps
    (``values="expmap"``) through :func:`to_features`, joint positions in metres (``"positions"``, the
    stochastic benchmark's stores) through :func:`positions_to_features`, which only ``xyz`` can hold."""
    if values == "positions":
        if rep != "xyz":
            raise ValueError(f"joint positions give xyz features only, not {rep!r} (no rotations exist)")
        return positions_to_features(poses, skeleton)
    if values != "expmap":
        raise ValueError(f"unknown pose values {values!r}; expected 'expmap' or 'positions'")
    return to_features(poses, skeleton, rep)
