"""Score predictions of any model, from any codebase, with the exact protocols of docs/protocols/.

Two metric families (``resolve.family_of(protocol)``, :mod:`posecast.evaluation.families`): local rotations
(:func:`score_rotations`) and joint positions in mm (:func:`score_positions`); :func:`score` takes flat
arrays of either and lets the protocol's family parse and score them. Both iterate the family's metrics
(``MetricFamily.metrics``): a metric added to a family is in every result.
"""

from __future__ import annotations

import numpy as np
import torch

from posecast.data.rows import check_rotations, rows_to_rotations
from posecast.errors import InputError, all_finite
from posecast.evaluation.protocols import PROTOCOLS, Protocol, get_protocol
from posecast.evaluation.resolve import family_of
from posecast.evaluation.window_export import check_windows, protocol_windows, warn_window_count
from posecast.metrics import PCK_THRESHOLDS, euler_error_per_sample, mpjpe, per_frame_metrics, until
from posecast.rotations import project_to_rotation
from posecast.skeleton import Skeleton, get_skeleton

__all__ = ["score", "parse_rotations", "to_positions", "check_metres", "score_rotations", "score_positions"]

#: the data's bones over the skeleton's in mm (median): people differ in size, units by 10× and 1000× (cm, m);
#: far above: no unit (data of no body at all, such as 1e200)
_BONE_SCALE_RANGE = (0.5, 20.0)
_UNIT_GUESSES = ((0.03, "metres", 1000), (0.3, "centimetres", 10))  # (largest scale, unit, factor to mm)
_SCALE_WINDOWS = 256  # windows the unit is judged on (spread over the set): the median needs no more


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

    ``seed``: the true seed rotations (N, Ts, K or J, 3, 3), which CMU's Euler mask also spans
    (docs/protocols/rotation.md#cmu-euler-8).
    """
    if pred.shape != target.shape:
        raise InputError(f"pred {tuple(pred.shape)} and target {tuple(target.shape)} differ in shape")
    n, t = pred.shape[:2]
    if n == 0 or t == 0:
        raise InputError(f"nothing to score: {n} samples of {t} frames")
    check_rotations(target, "target")
    metrics = list(family_of(protocol).metrics.values())
    horizons = tuple(h for h in protocol.horizons if h <= t)
    short = protocol.short_term_frames
    prefixes = (short,) if short is not None and t > short else ()
    # the family's own metrics in one pass; a metric of its own computes itself
    frames = per_frame_metrics(pred, target, skeleton, euler_batch=protocol.euler_batch, euler_prefixes=prefixes)
    frames.update({m.key: _own_values(m, pred, target, skeleton) for m in metrics if m.per_frame is not None})
    per_frame = {name: values.mean(0).numpy() for name, values in frames.items()}
    result: dict = {"protocol": protocol.name, "n_samples": int(n), "fps": protocol.fps}
    srnn = None
    if protocol.euler in ("martinez", "li"):
        # protocol: docs/protocols/rotation.md#h36m-srnn — H3.6M's Euler error is Martinez's: full skeleton,
        # a mask per sample.
        # protocol: docs/protocols/rotation.md#cmu-euler-8 — CMU's (Li et al.) masks over the window's seed and
        # target frames.
        # protocol: docs/protocols/rotation.md#the-metrics — on predictions projected to the nearest rotation,
        # as for every metric.
        projected = project_to_rotation(pred.to(torch.float64))
        full_target = _full(target.to(torch.float64), skeleton)
        mask_from = None
        if protocol.euler == "li":
            if seed is None:
                raise InputError(
                    f"protocol {protocol.name} masks Euler dimensions over the seed too: give the true seed "
                    "(a 'seed' array (N, Ts, F) beside pred and target), or score with `posecast evaluate`"
                )
            if seed.shape[0] != n:
                raise InputError(f"seed has {seed.shape[0]} samples, pred and target {n}")
            check_rotations(seed, "seed")
            mask_from = torch.cat([_full(seed.to(torch.float64), skeleton), full_target], dim=1)
        srnn = euler_error_per_sample(_full(projected, skeleton), full_target, mask_from=mask_from)  # (N, T)
        per_frame["euler"] = srnn.mean(0).numpy()
    result["per_frame"] = {m.key: _per_frame_json(per_frame[m.key], m) for m in metrics}
    table = {}
    for h in horizons:
        row = until(per_frame, h, PCK_THRESHOLDS, metrics=metrics)
        if prefixes and h <= short:
            # protocol: docs/protocols/rotation.md#amass-spl — short-term values come from a 24-frame
            # prediction's Euler mask.
            row["euler"] = float(np.sum(per_frame[f"euler@{short}"][:h]))
        table[str(h)] = row
    result["until"] = table
    if srnn is not None:
        result["srnn_euler"] = _per_action(srnn, actions, n)
    return result


def _own_values(metric, pred: torch.Tensor, target: torch.Tensor, skeleton: Skeleton) -> torch.Tensor:
    """(N, T) float64 values of a metric that computes itself (``Metric.per_frame``)."""
    values = torch.as_tensor(metric.per_frame(pred, target, skeleton), dtype=torch.float64)
    if values.shape != pred.shape[:2]:
        raise ValueError(
            f"metric {metric.key!r}: per_frame gave {tuple(values.shape)}, not (N, T) = {tuple(pred.shape[:2])}"
        )
    return values


def _per_frame_json(values: np.ndarray, metric) -> list | dict:
    """A metric's per-frame means as a result holds them: a list (T,), or per PCK threshold ``{rho: (T,)}``."""
    if metric.aggregation == "auc":
        return {str(rho): values[:, i].tolist() for i, rho in enumerate(PCK_THRESHOLDS)}
    return values.tolist()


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
    if not all_finite(x):
        raise InputError(f"{name} holds NaN or Inf values")
    if x.numel():
        _check_millimetres(x, skeleton=skeleton, name=name)
    return x


def _bone_scale(x: torch.Tensor, skeleton: Skeleton) -> float:
    """The median, over windows, frames and bones, of a joint's distance to its parent in ``x`` (N, T, P or J, 3)
    over the same distance of the skeleton's rest pose in mm: 1 for millimetres, 0.1 for cm, 0.001 for metres."""
    full = x.shape[-2] == skeleton.num_joints
    joints = list(range(skeleton.num_joints)) if full else list(skeleton.position_joints)
    parents = skeleton.parents if full else skeleton.position_parents
    rest = skeleton.positions_mm(torch.eye(3, dtype=torch.float64).expand(skeleton.num_joints, 3, 3))[joints]
    child = [k for k, p in enumerate(parents) if p >= 0]
    parent = [parents[k] for k in child]
    reference = (rest[child] - rest[parent]).norm(dim=-1)
    keep = reference > 1.0  # twins (coinciding joints) have no bone between them
    if not bool(keep.any()):
        return 1.0
    sample = x[:: max(1, x.shape[0] // _SCALE_WINDOWS)]
    lengths = (sample[..., child, :] - sample[..., parent, :]).norm(dim=-1)[..., keep]  # (n, T, bones)
    return float((lengths / reference[keep]).median())


def _check_millimetres(x: torch.Tensor, *, skeleton: Skeleton, name: str) -> None:
    """Judge the unit by the bones' lengths, not by the largest value (one outlier in metres passes that)."""
    scale = _bone_scale(x, skeleton)
    low, high = _BONE_SCALE_RANGE
    if low <= scale <= high:
        return
    unit, factor = next(((u, f) for limit, u, f in _UNIT_GUESSES if scale < limit), (None, None))
    guess = (
        f"it looks like {unit}; the 3D protocols take millimetres (× {factor})"
        if unit
        else "no body is that large; the 3D protocols take millimetres of this skeleton"
    )
    raise InputError(
        f"{name}: its bones are {scale:.3g} × the {skeleton.name} skeleton's in mm (median joint-to-parent "
        f"distance); {guess}"
    )


#: (lowest scale, unit, factor to metres) of positions that are not metres, judged by the bones
_NOT_METRES = ((300.0, "millimetres", 1000), (30.0, "centimetres", 100))


def check_metres(x: torch.Tensor, *, skeleton: Skeleton, name: str) -> None:
    """Joint positions (…, T, P or J, 3) of ``skeleton`` must be metres: judged by the bones' lengths against the
    skeleton's rest pose (as :func:`to_positions` judges millimetres), so one outlier does not decide."""
    scale = _bone_scale(x.to(torch.float64) * 1000.0, skeleton)
    low, high = _BONE_SCALE_RANGE
    if low <= scale <= high:
        return
    unit, factor = next(((u, f) for lowest, u, f in _NOT_METRES if lowest <= scale < 1000 * lowest), (None, None))
    guess = (
        f"it looks like {unit}; the stochastic protocols take metres (÷ {factor})"
        if unit
        else "no body is that size; the stochastic protocols take metres of this skeleton"
    )
    raise InputError(
        f"{name}: its bones are {scale:.3g} × the {skeleton.name} skeleton's in metres (median joint-to-parent "
        f"distance); {guess}"
    )


def score_positions(
    pred: torch.Tensor, target: torch.Tensor, *, protocol: Protocol, skeleton: Skeleton, actions=None
) -> dict:
    """Score joint positions in mm: ``pred`` and ``target`` (N, T, P or J, 3), completed from the truth
    by :func:`~posecast.metrics.complete_positions`; returns the ``posecast score --json`` dict of the
    3D protocols."""
    n, t = pred.shape[:2]
    if pred.shape[:2] != target.shape[:2]:
        raise InputError(f"pred {tuple(pred.shape)} and target {tuple(target.shape)} differ in windows or frames")
    if n == 0 or t == 0:
        raise InputError(f"nothing to score: {n} samples of {t} frames")
    # float64: a float32 prediction promotes to it window piece by window piece inside mpjpe (no whole copy)
    target = target.to(torch.float64)
    all_joints, predicted = mpjpe(pred, target, skeleton)  # (N, T) each
    if protocol.mpjpe_joints == "predicted":
        # protocol: docs/protocols/mpjpe.md#amass-3d-and-3dpw-3d — the published tables average the 18 predicted joints
        all_joints = predicted
    joint_pass = {"mpjpe": all_joints, "mpjpe{predicted}": predicted}  # the family's own metrics, keyed as entries
    metrics = list(family_of(protocol).metrics.values())
    per_frame = {
        m.key_for(skeleton): joint_pass[m.key] if m.per_frame is None else _own_values(m, pred, target, skeleton)
        for m in metrics
    }
    keys = list(per_frame)
    by_action = _per_action(torch.stack(list(per_frame.values()), -1), actions, n)  # name → (T, M) lists
    actions_out = {a: {k: [v[i] for v in values] for i, k in enumerate(keys)} for a, values in by_action.items()}
    # protocol: docs/protocols/mpjpe.md#mpjpe — the table's average row is the mean over actions.
    average = {m: np.mean([actions_out[a][m] for a in actions_out], axis=0).tolist() for m in keys}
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
    pred,
    target,
    *,
    protocol: str,
    skeleton: str | Skeleton | None = None,
    rep: str | None = "rotmat",
    actions=None,
    seed=None,
    fingerprint: str | None = None,
    data=None,
    subjects=None,
    sequences=None,
    starts=None,
    **options,
) -> dict:
    """Score flat predictions (N, T, F) against targets with a named protocol.

    The protocol's metric family parses the arrays and scores them: rotation protocols return
    ``{"protocol", "n_samples", "per_frame", "until", ["srnn_euler"]}``; the 3D protocols (family
    ``mpjpe``) take positions in mm (``rep`` is ignored) and return :func:`score_positions`' dict.
    ``rep=None`` infers the representation from the number of values a frame
    (:func:`~posecast.data.rows.infer_rep`). ``seed``: the true seed rows (N, Ts, F) in the target's
    layout, which CMU's Euler mask spans (docs/protocols/rotation.md#cmu-euler-8). ``fingerprint`` (of
    ``posecast windows``) or ``data`` (a store to cut the windows from) check that the targets are the protocol's
    (:func:`~posecast.evaluation.window_export.check_windows`; without them, a count of windows other
    than the protocol's is a warning).

    A stochastic protocol (its family ``sampled``) takes K futures a window, ``pred`` (N, K, T, J, 3) in metres, the
    true ``seed`` (its multimodal sets) and the windows' ``subjects``, ``sequences``, ``starts`` (the per-window
    values' names), all from ``data`` where not given; ``options`` are the family's (FID's classifier).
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
    family = family_of(proto)
    names = {}
    if family.sampled:
        names = {"subjects": subjects, "sequences": sequences, "starts": starts}
        if data is not None and (seed is None or any(v is None for v in names.values()) or actions is None):
            exported = protocol_windows(data, proto, target_frames=np.shape(target)[1] if np.ndim(target) > 1 else None)
            seed = exported.seed if seed is None else seed
            actions = exported.actions if actions is None else actions
            known = {"subjects": exported.extra["subjects"], "sequences": exported.sequences, "starts": exported.starts}
            names = {key: known[key] if value is None else value for key, value in names.items()}
    elif options:
        raise unknown_options(proto, options)
    given = target
    pred = family.parse(pred, skeleton=skel, rep=rep, name="pred")
    target = family.parse(target, skeleton=skel, rep=rep, name="target")
    seed = None if seed is None else family.parse(seed, skeleton=skel, rep=rep, name="seed")
    how = check_windows(
        given, actions, protocol=proto, skeleton=skel, rep=rep, fingerprint=fingerprint, data=data, count_warning=False
    )
    result = family.score(pred, target, protocol=proto, skeleton=skel, actions=actions, seed=seed, **names, **options)
    if not family.sampled:  # a stochastic result says itself whether its windows are the benchmark's
        warn_window_count(proto, len(target), how)  # after the scoring: a refused input is one line
    return result


def unknown_options(protocol: Protocol, options) -> InputError:
    """The error for options a protocol's family does not take (``--samples`` on a protocol of one future)."""
    family = family_of(protocol)
    flags = ", ".join(f"--{name.replace('_', '-')}" for name in options)
    takes = [p.name for p in PROTOCOLS.values() if set(options) <= set(family_of(p).options)]
    return InputError(
        f"{flags}: protocol {protocol.name} ({family.name}) predicts one future a window and takes no such option"
        + (f"; it goes with {', '.join(takes)}" if takes else "")
    )


def parse_rotations(x, *, skeleton: Skeleton, rep: str | None, name: str) -> torch.Tensor:
    """``score``'s flat (N, T, F) rows → (N, T, K or J, 3, 3) local rotations (:func:`score_rotations`
    checks that the target's are rotations)."""
    if np.ndim(x) != 3:
        raise InputError(f"{name} must have shape (N, T, J·D), got {tuple(np.shape(x))}")
    return rows_to_rotations(x, skeleton=skeleton, rep=rep, name=name)
