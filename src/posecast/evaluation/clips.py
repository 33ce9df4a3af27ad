"""What ``render`` and ``export`` draw or write: a :class:`~posecast.viz.inputs.Clip` of a motion file, of a
sample of a predictions file, or of a checkpoint's prediction of a protocol sample (or of a motion file's frames);
:func:`render_clip` draws one (PNG, GIF, MP4), :func:`export_clip` writes one as BVH.

It sits in the evaluation layer because a checkpoint predicts here, on the windows a protocol picks.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import torch

from posecast.errors import InputError
from posecast.evaluation.protocols import get_protocol
from posecast.evaluation.resolve import default_protocol, family_of
from posecast.evaluation.samples import protocol_samples
from posecast.fileio import atomic_output
from posecast.forecaster import Forecaster
from posecast.rotations import expmap_to_rotmat, project_to_rotation, rotmat_to_expmap
from posecast.skeleton import SKELETON_NAMES
from posecast.viz.colors import GROUND_TRUTH
from posecast.viz.inputs import Clip, is_predictions_file, motion_clip, prediction_clip, read_motion_file

__all__ = ["load_clip", "checkpoint_clip", "render_clip", "export_clip", "render_path", "bvh_path"]


def load_clip(
    input: str | Path | None = None,
    *,
    checkpoint: str | Path | None = None,
    protocol: str | None = None,
    data: str | Path | None = None,
    sample: int = 0,
    skeleton: str | None = None,
    rep: str = "rotmat",
    fps: float | None = None,
    start: int = 0,
    frames: int | None = None,
    trans: bool = False,
) -> Clip:
    """The clip of ``input`` (a motion file, or a predictions ``.npz`` of ``skeleton``/``rep``), or with
    ``checkpoint`` its prediction (see :func:`checkpoint_clip`)."""
    if checkpoint is not None:
        return checkpoint_clip(checkpoint, protocol=protocol, data=data, sample=sample, motion_file=input, start=start)
    if input is None:
        raise InputError("render: give an INPUT file, or --checkpoint with --protocol and --data")
    if is_predictions_file(input):
        if skeleton is None:
            raise InputError(f"{input}: a predictions file needs --skeleton ({' or '.join(SKELETON_NAMES)})")
        return prediction_clip(input, skeleton=skeleton, rep=rep, sample=sample, fps=fps)
    return motion_clip(input, start=start, frames=frames, trans=trans)


def checkpoint_clip(
    checkpoint: str | Path,
    *,
    protocol: str | None = None,
    data: str | Path | None = None,
    sample: int = 0,
    motion_file: str | Path | None = None,
    start: int = 0,
) -> Clip:
    """A checkpoint's (or run folder's) prediction beside the ground truth: of sample ``sample`` of
    ``protocol`` (default: the skeleton's usual one) on ``data``, else of the frames of ``motion_file``
    from ``start`` (the protocol's seed and target lengths)."""
    forecaster = Forecaster.load(checkpoint)
    skel = forecaster.skeleton
    proto = get_protocol(protocol) if protocol else default_protocol(skel.name)
    if not proto.accepts_skeleton(skel.name):
        raise InputError(
            f"{checkpoint}: model skeleton {skel.name!r} does not match protocol {proto.name} ({proto.skeleton})"
        )
    if family_of(proto).sampled:
        if data is None:
            raise InputError(f"render --checkpoint: protocol {proto.name} draws K futures of its windows; give --data")
        return _futures_clip(forecaster, protocol_samples(data, proto), sample, source=f"{data} ({proto.name})")
    if data is not None:
        samples = protocol_samples(data, proto)
        if not samples.scoring_skeleton().same_joints(skel):
            raise InputError(f"{data}: the data's skeleton has other joints than the model's {skel.name!r}")
        n = samples.seed.shape[0]
        if not 0 <= sample < n:
            raise InputError(f"{data}: --sample {sample} is outside the {n} samples of {proto.name}")
        seed, target = samples.seed[sample], samples.target[sample]  # (Ts, J, 3), (T, J, 3)
        source = f"{data} ({proto.name} sample {sample})"
    elif motion_file is not None:
        motion = read_motion_file(motion_file)
        if motion.skeleton != skel.name:
            raise InputError(f"{motion_file}: skeleton {motion.skeleton!r} does not match the model's {skel.name!r}")
        if abs(motion.fps - proto.fps) > 1e-6:
            raise InputError(f"{motion_file}: {motion.fps:g} fps, the model works at {proto.fps:g} fps")
        stop = start + proto.seed_frames + proto.target_frames
        if start < 0 or stop > motion.num_frames:
            raise InputError(f"{motion_file}: frames {start}..{stop} do not fit in the {motion.num_frames} frames")
        window = motion.expmap[start:stop]
        seed, target = window[: proto.seed_frames], window[proto.seed_frames :]
        source = str(motion_file)
    else:
        raise InputError("render --checkpoint: give --data (with --protocol) or an INPUT motion file")
    seed_t = torch.as_tensor(np.asarray(seed), dtype=torch.float32)[None]
    major = list(skel.major_joints)

    def as_modelled(expmap) -> torch.Tensor:
        # the joints the model predicts, the others (SMPL: the root) at rest, as in the prediction
        return skel.full_from_major(
            expmap_to_rotmat(torch.as_tensor(np.asarray(expmap)[:, major], dtype=torch.float64))
        )

    seed_rot, truth = as_modelled(seed), as_modelled(target)
    if forecaster.rep == "xyz":  # a positions model (siMLPe): its joints where it puts them, the rest from the truth
        from posecast.metrics import complete_positions  # here: `export` needs no metrics and no matplotlib
        from posecast.viz.render import positions_from_rotations

        pred_mm = forecaster.predict_positions(seed_t, target.shape[0], joints="predicted")[0].to(
            torch.float64
        )  # (T, P, 3)
        truth_pos = torch.from_numpy(positions_from_rotations(truth, skel))  # (T, J, 3): the joints it does not predict
        drawn = complete_positions(pred_mm / skel.mm_per_unit, truth_pos, skel).numpy()
        return Clip(
            skeleton=skel,
            fps=proto.fps,
            tracks={"ground truth": truth},
            seed=seed_rot,
            source=source,
            positions={"prediction": drawn},
        )
    pred = forecaster.predict(seed_t, target.shape[0])[0].to(torch.float64)  # (T, K, 3, 3)
    tracks = {"prediction": skel.full_from_major(project_to_rotation(pred)), "ground truth": truth}
    return Clip(skeleton=skel, fps=proto.fps, tracks=tracks, seed=seed_rot, source=source)


def _futures_clip(forecaster: Forecaster, samples, sample: int, *, source: str) -> Clip:
    """Window ``sample`` of a stochastic protocol: the K futures ``evaluate`` draws (noise seeded with 0), the best
    of them by ADE as the prediction, the observation and the truth, in metres with the root at the origin."""
    from posecast.evaluation.futures import window_futures  # here: `export` samples nothing

    n = samples.seed.shape[0]
    if not 0 <= sample < n:
        raise InputError(f"{source}: --sample {sample} is outside the {n} windows")
    found = window_futures({"prediction": forecaster}, samples, windows=[sample])
    futures = found.futures["prediction"][0]  # (K, T, J, 3)
    return Clip(
        skeleton=found.skeleton,
        fps=found.fps,
        tracks={},
        positions={"prediction": futures[found.best["prediction"][0]], GROUND_TRUTH: found.truth[0]},
        seed_positions=found.observation[0],
        futures={"prediction": futures} if len(futures) > 1 else {},
        source=f"{source} window {sample}",
    )


def render_path(out: str | Path) -> Path:
    """``out`` if :func:`render_clip` can write it (by its suffix), else an InputError (check before the work)."""
    out = Path(out)
    if out.suffix.lower() not in (".png", ".gif", ".mp4"):
        raise InputError(f"{out}: output must be .png, .gif or .mp4")
    return out


def bvh_path(out: str | Path) -> Path:
    """``out`` if it names a BVH file, else an InputError (check before the work)."""
    out = Path(out)
    if out.suffix.lower() != ".bvh":
        raise InputError(f"{out}: the output of 'export bvh' must end in .bvh")
    return out


def render_clip(
    clip: Clip,
    out: str | Path,
    *,
    layout: str = "side",
    up: str = "auto",
    every: int = 5,
    seed_frames: int | None = None,
) -> Path:
    """Draw ``clip`` into ``out`` by its suffix: ``.png`` (every ``every``-th frame), ``.gif`` or ``.mp4``
    (the last ``seed_frames`` seed frames first; None: all). ``up``: the data axis that points up, or
    ``"auto"`` (from the root rotation)."""
    from posecast.viz.render import detect_up, positions_from_rotations, positions_up, render  # matplotlib only here

    out = render_path(out)
    if every < 1:
        raise InputError(f"--every must be at least 1, got {every}")
    skel = clip.skeleton
    if up == "auto" and (clip.seed is not None or clip.tracks):
        first = clip.seed if clip.seed is not None else next(iter(clip.tracks.values()))
        up = detect_up(first[:, 0].numpy(), composition=skel.composition)
    elif up == "auto":  # positions alone: no root rotation to ask
        up = positions_up(next(iter(clip.positions.values())), skel)
    tracks = {k: np.asarray(v) for k, v in clip.positions.items()}  # positions already (a positions model)
    tracks.update({k: positions_from_rotations(v, skel, trans=clip.trans.get(k)) for k, v in clip.tracks.items()})
    seed = clip.seed_positions if clip.seed is None else positions_from_rotations(clip.seed, skel)
    options = {"layout": layout, "up": up, "futures": clip.futures}
    if out.suffix.lower() == ".png":
        options["every"] = every
    elif seed is not None and seed_frames is not None:
        seed = seed[-seed_frames:] if seed_frames > 0 else None
    with atomic_output(out) as tmp:  # an old file stays whole until the new one is complete
        render(tmp, tracks, parents=skel.parents, fps=clip.fps, seed=seed, joint_names=skel.joint_names, **options)
    return out


def export_clip(
    clip: Clip,
    out: str | Path,
    *,
    track: str = "prediction",
    with_seed: bool = True,
    scale: float = 1.0,
    order: str = "ZYX",
) -> tuple[Path, int]:
    """Write ``clip``'s ``track`` (``"prediction"`` or ``"target"``; a motion file's one track) as BVH,
    after its seed frames where ``with_seed``; returns the file and its number of frames."""
    from posecast.data.formats.bvh import write_bvh  # here: `render` needs no BVH writer

    out = bvh_path(out)
    label = {"prediction": "prediction", "target": "ground truth"}[track]
    if not clip.tracks:
        raise InputError(f"{clip.source}: holds joint positions; export bvh writes rotations")
    if label not in clip.tracks:
        label = next(iter(clip.tracks))  # a motion file has the one track "sequence"
    local = clip.tracks[label]  # (T, J, 3, 3)
    if clip.seed is not None and with_seed:
        local = torch.cat([clip.seed, local], dim=0)
    path = write_bvh(
        out,
        rotmat_to_expmap(local).numpy(),
        skeleton=clip.skeleton,
        fps=clip.fps,
        trans=clip.trans.get(label),
        scale=scale,
        rotation_order=order,
    )
    return path, local.shape[0]
