"""``posecast render``: draw a motion file, a sample of a predictions file, or a checkpoint's prediction.

Outputs by suffix: ``.png`` (a Fig. 7-style strip), ``.gif`` or ``.mp4`` (an animation; MP4 needs ffmpeg).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import torch

from posecast.cli._args import UP_CHOICES, nonnegative_int, positive_float, positive_int
from posecast.cli._help import motion_file_help, predictions_fps_help
from posecast.errors import InputError
from posecast.fileio import atomic_output
from posecast.rotations import REPRESENTATION_SIZES, expmap_to_rotmat, project_to_rotation
from posecast.skeleton import SKELETON_NAMES

__all__ = ["register", "run", "load_clip"]


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "render",
        help="draw a sequence, a prediction sample or a checkpoint's prediction as PNG, GIF or MP4",
        description="Render skeletons. INPUT is a motion file or a "
        "predictions .npz (pred, target (N, T, J·D), optional seed) as 'posecast score' reads it. "
        "With --checkpoint, the model predicts from a protocol sample (--protocol, --data) or from "
        "frames of INPUT.",
    )
    p.add_argument("input", nargs="?", default=None, metavar="INPUT", help=f"{motion_file_help()}, or predictions .npz")
    p.add_argument("--out", required=True, metavar="FILE", help="output .png, .gif or .mp4")
    p.add_argument(
        "--start", type=nonnegative_int, default=0, help="first frame of a motion file (at the reader's rate)"
    )
    p.add_argument(
        "--frames", type=positive_int, default=None, help="number of frames of a motion file (default: to the end)"
    )
    p.add_argument(
        "--sample", type=nonnegative_int, default=0, help="sample index in a predictions file or protocol (default 0)"
    )
    p.add_argument("--skeleton", default=None, choices=SKELETON_NAMES, help="skeleton of a predictions file")
    p.add_argument(
        "--rep", default=None, choices=tuple(REPRESENTATION_SIZES), help="representation (default: inferred)"
    )
    p.add_argument("--fps", type=positive_float, default=None, help=predictions_fps_help())
    p.add_argument("--checkpoint", default=None, metavar="CKPT", help="a checkpoint or run folder to predict with")
    p.add_argument("--protocol", default=None, help="protocol of the sample to predict (with --checkpoint)")
    p.add_argument(
        "--data", default=None, metavar="DIR", help="prepared store or raw H3.6M folder (with --checkpoint --protocol)"
    )
    p.add_argument("--every", type=positive_int, default=5, help="PNG strip: draw every k-th frame (default 5)")
    p.add_argument("--layout", default="side", choices=("side", "overlay"), help="tracks side by side or overlaid")
    p.add_argument(
        "--up", default="auto", choices=UP_CHOICES, help="data axis that points up (default: from the root rotation)"
    )
    p.add_argument("--trans", action="store_true", help="keep the root translation (BVH inputs)")
    p.add_argument(
        "--seed-frames",
        type=nonnegative_int,
        default=None,
        help="animation: how many seed frames to play first (default all)",
    )
    p.set_defaults(func=run)


def load_clip(args: argparse.Namespace):
    """The :class:`~posecast.viz.inputs.Clip` that ``args`` name (shared with ``posecast export``)."""
    from posecast.viz.inputs import is_predictions_file, motion_clip, prediction_clip

    if args.checkpoint is not None:
        return _checkpoint_clip(args)
    if args.input is None:
        raise InputError("render: give an INPUT file, or --checkpoint with --protocol and --data")
    if is_predictions_file(args.input):
        if args.skeleton is None:
            raise InputError(f"{args.input}: a predictions file needs --skeleton ({' or '.join(SKELETON_NAMES)})")
        return prediction_clip(args.input, skeleton=args.skeleton, rep=args.rep, sample=args.sample, fps=args.fps)
    return motion_clip(args.input, start=args.start, frames=args.frames, trans=getattr(args, "trans", False))


def _checkpoint_clip(args: argparse.Namespace):
    from posecast.evaluation.protocols import default_protocol, get_protocol
    from posecast.evaluation.samples import protocol_samples
    from posecast.forecaster import Forecaster
    from posecast.viz.inputs import Clip, read_motion_file

    forecaster = Forecaster.load(args.checkpoint)
    skel = forecaster.skeleton
    proto = get_protocol(args.protocol) if args.protocol else default_protocol(skel.name)
    if not proto.accepts_skeleton(skel.name):
        raise InputError(
            f"{args.checkpoint}: model skeleton {skel.name!r} does not match protocol {proto.name} ({proto.skeleton})"
        )
    if args.data is not None:
        samples = protocol_samples(args.data, proto)
        if not samples.scoring_skeleton().same_joints(skel):
            raise InputError(f"{args.data}: the data's skeleton has other joints than the model's {skel.name!r}")
        n = samples.seed.shape[0]
        if not 0 <= args.sample < n:
            raise InputError(f"{args.data}: --sample {args.sample} is outside the {n} samples of {proto.name}")
        seed, target = samples.seed[args.sample], samples.target[args.sample]  # (Ts, J, 3), (T, J, 3)
        source = f"{args.data} ({proto.name} sample {args.sample})"
    elif args.input is not None:
        motion = read_motion_file(args.input)
        if motion.skeleton != skel.name:
            raise InputError(f"{args.input}: skeleton {motion.skeleton!r} does not match the model's {skel.name!r}")
        if abs(motion.fps - proto.fps) > 1e-6:
            raise InputError(f"{args.input}: {motion.fps:g} fps, the model works at {proto.fps:g} fps")
        stop = args.start + proto.seed_frames + proto.target_frames
        if args.start < 0 or stop > motion.num_frames:
            raise InputError(f"{args.input}: frames {args.start}..{stop} do not fit in the {motion.num_frames} frames")
        window = motion.expmap[args.start : stop]
        seed, target = window[: proto.seed_frames], window[proto.seed_frames :]
        source = str(args.input)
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
    if forecaster.rep == "xyz":  # a positions model (siMLPe): its joints where it puts them, the rest as SPEC §7
        from posecast.metrics import complete_positions
        from posecast.viz.render import positions_from_rotations

        pred_mm = forecaster.predict_positions(seed_t, target.shape[0])[0].to(torch.float64)  # (T, P, 3)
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


def run(args: argparse.Namespace) -> int:
    from posecast.viz.render import detect_up, positions_from_rotations, render

    out = Path(args.out)
    if out.suffix.lower() not in (".png", ".gif", ".mp4"):
        raise InputError(f"{out}: output must be .png, .gif or .mp4")
    clip = load_clip(args)
    skel = clip.skeleton
    up = args.up
    if up == "auto":
        first = clip.seed if clip.seed is not None else next(iter(clip.tracks.values()))
        up = detect_up(first[:, 0].numpy(), composition=skel.composition)
    tracks = {k: np.asarray(v) for k, v in clip.positions.items()}  # positions already (a positions model)
    tracks.update({k: positions_from_rotations(v, skel, trans=clip.trans.get(k)) for k, v in clip.tracks.items()})
    seed = None if clip.seed is None else positions_from_rotations(clip.seed, skel)
    options = {"layout": args.layout, "up": up}
    if out.suffix.lower() == ".png":
        options["every"] = args.every
    elif seed is not None and args.seed_frames is not None:
        seed = seed[-args.seed_frames :] if args.seed_frames > 0 else None
    if args.every < 1:
        raise InputError(f"--every must be at least 1, got {args.every}")
    with atomic_output(out) as tmp:  # an old file stays whole until the new one is complete
        render(tmp, tracks, parents=skel.parents, fps=clip.fps, seed=seed, joint_names=skel.joint_names, **options)
    path = out
    print(f"wrote {path}")
    return 0
