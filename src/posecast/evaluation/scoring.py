"""Score predictions of any model, from any codebase, with the exact protocols of SPEC §4–5."""

from __future__ import annotations

import numpy as np
import torch

from posecast.errors import InputError
from posecast.evaluation.protocols import Protocol, get_protocol
from posecast.metrics import PCK_THRESHOLDS, euler_error_per_sample, per_frame_metrics, until
from posecast.rotations import REPRESENTATION_SIZES, convert, project_to_rotation
from posecast.skeleton import Skeleton, get_skeleton

__all__ = ["score", "to_local_rotations", "score_rotations"]

_ROTATION_TOLERANCE = 1e-3


def to_local_rotations(x, *, skeleton: Skeleton, rep: str, name: str = "array") -> torch.Tensor:
    """(N, T, F) flat poses → (N, T, K or J, 3, 3) float64 local rotations.

    F is K·D (the major joints), J·D (every joint) or, for H3.6M exp-maps, Martinez's 99
    columns (3 root position + 32 joints × 3) taken as they are.
    """
    if rep not in REPRESENTATION_SIZES:
        raise InputError(f"unknown representation {rep!r}; expected one of {', '.join(REPRESENTATION_SIZES)}")
    x = torch.as_tensor(np.asarray(x), dtype=torch.float64)
    if x.dim() != 3:
        raise InputError(f"{name} must have shape (N, T, J·D), got {tuple(x.shape)}")
    if not torch.isfinite(x).all():
        raise InputError(f"{name} holds NaN or Inf values")
    d = REPRESENTATION_SIZES[rep]
    features = x.shape[-1]
    if skeleton.name == "h36m" and rep == "expmap" and features == 3 + 3 * skeleton.num_joints:
        x = x[..., 3:]  # Martinez rows: drop the root position
    elif features not in (skeleton.num_major * d, skeleton.num_joints * d):
        raise InputError(
            f"{name} has {features} values a frame; {skeleton.name} {rep} takes {skeleton.num_major * d} "
            f"(major joints) or {skeleton.num_joints * d} (all joints)"
            + (" or 99 (Martinez rows)" if skeleton.name == "h36m" and rep == "expmap" else "")
        )
    joints = x.unflatten(-1, (-1, d))
    if rep == "quat":
        norms = joints.norm(dim=-1)
        if bool((norms < 1e-6).any()):
            raise InputError(f"{name} holds zero-norm quaternions, which are not rotations")
        joints = joints / norms[..., None]
    return convert(joints, rep, "rotmat").unflatten(-1, (3, 3))


def _check_rotations(rot: torch.Tensor, name: str) -> None:
    eye = torch.eye(3, dtype=rot.dtype)
    error = (rot @ rot.transpose(-1, -2) - eye).abs().amax()
    if error > _ROTATION_TOLERANCE or bool((torch.linalg.det(rot) <= 0).any()):
        raise InputError(f"{name} is not made of rotation matrices (largest |RRᵀ − I| = {float(error):.3g})")


def score_rotations(
    pred: torch.Tensor,
    target: torch.Tensor,
    *,
    protocol: Protocol,
    skeleton: Skeleton,
    actions=None,
) -> dict:
    """Score local rotations (N, T, K or J, 3, 3); returns the ``posecast score --json`` dict."""
    if pred.shape != target.shape:
        raise InputError(f"pred {tuple(pred.shape)} and target {tuple(target.shape)} differ in shape")
    n, t = pred.shape[:2]
    if n == 0 or t == 0:
        raise InputError(f"nothing to score: {n} samples of {t} frames")
    _check_rotations(target, "target")
    horizons = tuple(h for h in protocol.horizons if h <= t)
    short = protocol.short_term_frames
    prefixes = (short,) if short is not None and t > short else ()
    frames = per_frame_metrics(pred, target, skeleton, euler_batch=protocol.euler_batch, euler_prefixes=prefixes)
    per_frame = {name: values.mean(0).numpy() for name, values in frames.items()}
    result: dict = {"protocol": protocol.name, "n_samples": int(n)}
    srnn = None
    if protocol.is_h36m:
        # protocol: SPEC §5 — H3.6M's Euler error is Martinez's: full skeleton, per-sample mask;
        # protocol: SPEC §4 — on predictions projected to the nearest rotation, as every metric.
        projected = project_to_rotation(pred.to(torch.float64))
        srnn = euler_error_per_sample(_h36m_full(projected, skeleton), _h36m_full(target.to(torch.float64), skeleton))  # (N, T)
        per_frame["euler"] = srnn.mean(0).numpy()
    result["per_frame"] = {
        "euler": per_frame["euler"].tolist(),
        "joint_angle": per_frame["joint_angle"].tolist(),
        "positional": per_frame["positional"].tolist(),
        "pck": {str(rho): per_frame["pck"][:, i].tolist() for i, rho in enumerate(PCK_THRESHOLDS)},
    }
    table = {}
    for h in horizons:
        row = until(per_frame, h, PCK_THRESHOLDS)
        if prefixes and h <= short:
            # protocol: SPEC §5 — short-term values come from a 24-frame prediction's Euler mask.
            row["euler"] = float(np.sum(per_frame[f"euler@{short}"][:h]))
        table[str(h)] = row
    result["until"] = table
    if srnn is not None:
        result["srnn_euler"] = _per_action(srnn, actions, n)
    return result


def _h36m_full(rot: torch.Tensor, skeleton: Skeleton) -> torch.Tensor:
    """All 32 joints for Martinez's Euler error: given joints as they are, missing ones identity ("zero")."""
    if rot.shape[-3] == skeleton.num_joints:
        return rot
    return skeleton.full_from_major(rot)


def _per_action(errors: torch.Tensor, actions, n: int) -> dict[str, list[float]]:
    if actions is None:
        return {"all": errors.mean(0).tolist()}
    actions = np.asarray(actions).astype(str)
    if actions.shape != (n,):
        raise InputError(f"actions must have one name per sample ({n}), got shape {actions.shape}")
    return {a: errors[torch.from_numpy(actions == a)].mean(0).tolist() for a in dict.fromkeys(actions.tolist())}


def score(pred, target, *, protocol: str, skeleton: str | None = None, rep: str = "rotmat", actions=None) -> dict:
    """Score flat predictions (N, T, F) against targets with a named protocol.

    Returns the JSON-ready dict ``{"protocol", "n_samples", "per_frame", "until", ["srnn_euler"]}``.
    """
    proto = get_protocol(protocol)
    if skeleton is None and proto.uses_data_skeleton:
        raise InputError(f"protocol {proto.name} scores a store's own skeleton: use `posecast evaluate` on that store, or score(..., skeleton=store.skeleton_object()) in Python")
    skel = get_skeleton(skeleton or proto.skeleton) if isinstance(skeleton, (str, type(None))) else skeleton
    if not proto.accepts_skeleton(skel.name):
        raise InputError(f"protocol {proto.name} scores the {proto.skeleton} skeleton, not {skel.name}")
    pred_rot = to_local_rotations(pred, skeleton=skel, rep=rep, name="pred")
    target_rot = to_local_rotations(target, skeleton=skel, rep=rep, name="target")
    return score_rotations(pred_rot, target_rot, protocol=proto, skeleton=skel, actions=actions)
