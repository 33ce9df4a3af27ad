"""Score predictions of any model, from any codebase, with the exact protocols of SPEC §4–5, §7, §9.

Two metric families (``Protocol.metric``): local rotations (:func:`score_rotations`) and joint
positions in mm (:func:`score_positions`); :func:`score` takes flat arrays of either.
"""

from __future__ import annotations

import numpy as np
import torch

from posecast.errors import InputError
from posecast.evaluation.protocols import Protocol, get_protocol
from posecast.metrics import PCK_THRESHOLDS, euler_error_per_sample, mpjpe, per_frame_metrics, until
from posecast.metrics.per_frame import all_finite
from posecast.rotations import REPRESENTATION_SIZES, convert, project_to_rotation
from posecast.rotations.protocol import rotation_defects
from posecast.skeleton import Skeleton, get_skeleton

__all__ = ["score", "infer_rep", "to_local_rotations", "to_positions", "score_rotations", "score_positions"]

_ROTATION_TOLERANCE = 1e-3
_METRES_LIMIT = 10.0  # a body's joints lie metres apart: in mm some |x| is far above 10


def infer_rep(features: int, *, skeleton: Skeleton, name: str = "array") -> str:
    """The rotation representation that ``features`` values a frame must be on ``skeleton``.

    K·D (major joints) or J·D (all joints) for D = 9, 4, 3, and the dataset's raw exp-map rows
    (3 + 3J: Martinez's 99 H3.6M columns, Li et al.'s 117 CMU ones); for the presets every count
    names one representation.
    """
    sizes = {rep: (skeleton.num_major * d, skeleton.num_joints * d) for rep, d in REPRESENTATION_SIZES.items()}
    found = [rep for rep, counts in sizes.items() if features in counts]
    if features == 3 + 3 * skeleton.num_joints:
        found.append("expmap")  # raw rows: root position + every joint's exp-map
    if len(found) == 1:
        return found[0]
    if found:
        raise InputError(
            f"{name} has {features} values a frame, which fits {' and '.join(found)}: give the representation (--rep)"
        )
    accepted = ", ".join(f"{a} or {b} ({rep})" for rep, (a, b) in sizes.items())
    rows = f" or {3 + 3 * skeleton.num_joints} (raw exp-map rows)"
    raise InputError(f"{name} has {features} values a frame; {skeleton.name} takes {accepted}{rows}")


def to_local_rotations(x, *, skeleton: Skeleton, rep: str | None, name: str = "array") -> torch.Tensor:
    """(N, T, F) flat poses → (N, T, K or J, 3, 3) local rotations.

    F is K·D (the major joints), J·D (every joint) or, for exp-maps, the dataset's raw rows (3 root
    position + J joints × 3: Martinez's 99 H3.6M columns, Li et al.'s 117 CMU ones) taken as they
    are. ``rep=None`` infers the representation from F (:func:`infer_rep`). Rotation matrices keep a
    float32 input's dtype (the metrics cast each batch to float64, exactly, and a whole float64
    copy would double the memory); the other representations are converted in float64.
    """
    if rep is not None and rep not in REPRESENTATION_SIZES:
        raise InputError(f"unknown representation {rep!r}; expected one of {', '.join(REPRESENTATION_SIZES)}")
    x = torch.as_tensor(np.asarray(x))
    if rep is None and x.dim() == 3:
        rep = infer_rep(x.shape[-1], skeleton=skeleton, name=name)
    if rep != "rotmat" or x.dtype not in (torch.float32, torch.float64):
        x = x.to(torch.float64)
    if x.dim() != 3:
        raise InputError(f"{name} must have shape (N, T, J·D), got {tuple(x.shape)}")
    if not all_finite(x):
        raise InputError(f"{name} holds NaN or Inf values")
    d = REPRESENTATION_SIZES[rep]
    features = x.shape[-1]
    if rep == "expmap" and features == 3 + 3 * skeleton.num_joints:
        x = x[..., 3:]  # raw dataset rows: drop the root position
    elif features not in (skeleton.num_major * d, skeleton.num_joints * d):
        raise InputError(
            f"{name} has {features} values a frame; {skeleton.name} {rep} takes {skeleton.num_major * d} "
            f"(major joints) or {skeleton.num_joints * d} (all joints)"
            + (f" or {3 + 3 * skeleton.num_joints} (raw rows)" if rep == "expmap" else "")
        )
    joints = x.unflatten(-1, (-1, d))
    if rep == "quat":
        norms = joints.norm(dim=-1)
        if bool((norms < 1e-6).any()):
            raise InputError(f"{name} holds zero-norm quaternions, which are not rotations")
        joints = joints / norms[..., None]
    return convert(joints, rep, "rotmat").unflatten(-1, (3, 3))


def _check_rotations(rot: torch.Tensor, name: str, *, chunk: int = 64) -> None:
    # In the input's dtype and by chunks of samples: a 1e-3 tolerance needs no float64 copy.
    error, positive = 0.0, True
    for begin in range(0, rot.shape[0], chunk):
        orthogonality, det = rotation_defects(rot[begin : begin + chunk])
        error = max(error, float(orthogonality.amax()))
        positive = positive and bool((det > 0).all())  # with RᵀR ≈ I, det is ±1: its sign tells a reflection
    if error > _ROTATION_TOLERANCE or not positive:
        raise InputError(f"{name} is not made of rotation matrices (largest |RᵀR − I| = {error:.3g})")


def score_rotations(
    pred: torch.Tensor,
    target: torch.Tensor,
    *,
    protocol: Protocol,
    skeleton: Skeleton,
    actions=None,
    seed: torch.Tensor | None = None,
) -> dict:
    """Score local rotations (N, T, K or J, 3, 3); returns the ``posecast score --json`` dict.

    ``seed``: the true seed rotations (N, Ts, J, 3, 3), which CMU's Euler mask also spans (SPEC §9).
    """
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
    result: dict = {"protocol": protocol.name, "n_samples": int(n), "fps": protocol.fps}
    srnn = None
    if protocol.euler in ("martinez", "li"):
        # protocol: SPEC §5 — H3.6M's Euler error is Martinez's: full skeleton, per-sample mask;
        # protocol: SPEC §9 — CMU's (Li et al.) masks over the window's seed and target frames;
        # protocol: SPEC §4 — on predictions projected to the nearest rotation, as every metric.
        projected = project_to_rotation(pred.to(torch.float64))
        full_target = _full(target.to(torch.float64), skeleton)
        mask_from = None
        if protocol.euler == "li":
            if seed is None:
                raise InputError(
                    f"protocol {protocol.name} masks Euler dimensions over the seed too: "
                    "score it with `posecast evaluate` or `baseline`"
                )
            mask_from = torch.cat([_full(seed.to(torch.float64), skeleton), full_target], dim=1)
        srnn = euler_error_per_sample(_full(projected, skeleton), full_target, mask_from=mask_from)  # (N, T)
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


def _full(rot: torch.Tensor, skeleton: Skeleton) -> torch.Tensor:
    """All joints for Martinez's Euler error: given joints as they are, missing ones identity ("zero")."""
    if rot.shape[-3] == skeleton.num_joints:
        return rot
    return skeleton.full_from_major(rot)


def _per_action(errors: torch.Tensor, actions, n: int) -> dict[str, list]:
    if actions is None:
        return {"all": errors.mean(0).tolist()}
    actions = np.asarray(actions).astype(str)
    if actions.shape != (n,):
        raise InputError(f"actions must have one name per sample ({n}), got shape {actions.shape}")
    return {a: errors[torch.from_numpy(actions == a)].mean(0).tolist() for a in dict.fromkeys(actions.tolist())}


def to_positions(x, *, skeleton: Skeleton, name: str = "array") -> torch.Tensor:
    """Joint positions in mm — (N, T, P or J, 3) or flat (N, T, P·3 or J·3) — → (N, T, P or J, 3) float64.

    P counts the skeleton's position joints (H3.6M 22, CMU 25), J all its joints (32, 38).
    """
    x = torch.as_tensor(np.asarray(x))
    if not (x.is_floating_point() or x.dtype in (torch.int32, torch.int64)):
        raise InputError(f"{name} must hold numbers, got {x.dtype}")
    x = x.to(torch.float64)
    counts = (len(skeleton.position_joints), skeleton.num_joints)
    if x.dim() == 3 and x.shape[-1] % 3 == 0 and x.shape[-1] // 3 in counts:
        x = x.unflatten(-1, (-1, 3))
    if x.dim() != 4 or x.shape[-1] != 3 or x.shape[-2] not in counts:
        raise InputError(
            f"{name} must have shape (N, T, {counts[0]} or {counts[1]}, 3) or (N, T, {3 * counts[0]} or "
            f"{3 * counts[1]}) for the {skeleton.name} skeleton's positions, got {tuple(x.shape)}"
        )
    if not torch.isfinite(x).all():
        raise InputError(f"{name} holds NaN or Inf values")
    if x.numel() and float(x.abs().max()) < _METRES_LIMIT:
        raise InputError(
            f"{name} looks like metres (largest |x| = {float(x.abs().max()):.3g}); "
            "the 3D protocols take millimetres (× 1000)"
        )
    return x


def score_positions(
    pred: torch.Tensor, target: torch.Tensor, *, protocol: Protocol, skeleton: Skeleton, actions=None
) -> dict:
    """Score joint positions in mm: ``pred`` (N, T, P or J, 3), ``target`` (N, T, J, 3) (or P joints,
    then the others count as exact); returns the ``posecast score --json`` dict of the 3D protocols."""
    n, t = pred.shape[:2]
    if pred.shape[:2] != target.shape[:2]:
        raise InputError(f"pred {tuple(pred.shape)} and target {tuple(target.shape)} differ in windows or frames")
    if n == 0 or t == 0:
        raise InputError(f"nothing to score: {n} samples of {t} frames")
    joints = list(skeleton.position_joints)
    if target.shape[-2] == len(joints):  # only the predicted joints given: the others are exact
        full = torch.zeros(n, t, skeleton.num_joints, 3, dtype=target.dtype)
        full[..., joints, :] = target
        target = full
    if pred.shape[-2] == skeleton.num_joints:
        pred = pred[..., joints, :]
    all_joints, predicted = mpjpe(pred.to(torch.float64), target.to(torch.float64), skeleton)  # (N, T) each
    key = f"mpjpe{len(joints)}"
    per_frame = {"mpjpe": all_joints, key: predicted}
    by_action = _per_action(torch.stack([all_joints, predicted], -1), actions, n)  # name → (T, 2) lists
    actions_out = {a: {"mpjpe": [v[0] for v in values], key: [v[1] for v in values]} for a, values in by_action.items()}
    # protocol: SPEC §7 — the table's average row is the mean over actions.
    average = {m: np.mean([actions_out[a][m] for a in actions_out], axis=0).tolist() for m in ("mpjpe", key)}
    frames = [f for f in protocol.report_frames if f < t]
    labels = dict(zip(protocol.report_frames, protocol.report_ms))
    return {
        "protocol": protocol.name,
        "n_samples": int(n),
        "fps": protocol.fps,
        "unit": "mm",
        "horizons_ms": [labels[f] for f in frames],
        "report_frames": frames,
        "per_frame": {m: v.mean(0).tolist() for m, v in per_frame.items()},
        "actions": actions_out,
        "average": average,
        "at_ms": {str(labels[f]): {m: average[m][f] for m in average} for f in frames},
    }


def score(
    pred, target, *, protocol: str, skeleton: str | None = None, rep: str | None = "rotmat", actions=None
) -> dict:
    """Score flat predictions (N, T, F) against targets with a named protocol.

    Rotation protocols return ``{"protocol", "n_samples", "per_frame", "until", ["srnn_euler"]}``;
    the 3D protocols (``Protocol.metric == "mpjpe"``) take positions in mm (``rep`` is ignored) and
    return :func:`score_positions`' dict. ``rep=None`` infers the representation from the
    number of values a frame (:func:`infer_rep`).
    """
    proto = get_protocol(protocol)
    if skeleton is None and proto.uses_data_skeleton:
        raise InputError(
            f"protocol {proto.name} scores a store's own skeleton: use `posecast evaluate` on that store, "
            "or score(..., skeleton=store.skeleton_object()) in Python"
        )
    skel = get_skeleton(skeleton or proto.skeleton) if isinstance(skeleton, (str, type(None))) else skeleton
    if not proto.accepts_skeleton(skel.name):
        raise InputError(f"protocol {proto.name} scores the {proto.skeleton} skeleton, not {skel.name}")
    if proto.metric == "mpjpe":
        pred_pos = to_positions(pred, skeleton=skel, name="pred")
        target_pos = to_positions(target, skeleton=skel, name="target")
        if pred_pos.shape[:2] != target_pos.shape[:2]:
            raise InputError(
                f"pred {tuple(pred_pos.shape)} and target {tuple(target_pos.shape)} differ in windows or frames"
            )
        return score_positions(pred_pos, target_pos, protocol=proto, skeleton=skel, actions=actions)
    pred_rot = to_local_rotations(pred, skeleton=skel, rep=rep, name="pred")
    target_rot = to_local_rotations(target, skeleton=skel, rep=rep, name="target")
    return score_rotations(pred_rot, target_rot, protocol=proto, skeleton=skel, actions=actions)
