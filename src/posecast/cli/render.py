"""``posecast render``: draw a motion file, a sample of a predictions file, or a checkpoint's prediction.

Outputs by suffix: ``.png`` (a Fig. 7-style strip), ``.gif`` or ``.mp4`` (an animation; MP4 needs ffmpeg).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from posecast.cli._args import add_clip_options, add_up_option, clip_arguments, nonnegative_int, positive_int
from posecast.errors import InputError
from posecast.fileio import atomic_output

__all__ = ["register", "run"]


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "render",
        help="draw a sequence, a prediction sample or a checkpoint's prediction as PNG, GIF or MP4",
        description="Render skeletons. INPUT is a motion file (.bvh; H3.6M .txt/.npz; AMASS .npz) or a "
        "predictions .npz (pred, target (N, T, J·D), optional seed) as 'posecast score' reads it. "
        "With --checkpoint, the model predicts from a protocol sample (--protocol, --data) or from "
        "frames of INPUT.",
    )
    add_clip_options(p)
    p.add_argument("--out", required=True, metavar="FILE", help="output .png, .gif or .mp4")
    p.add_argument("--every", type=positive_int, default=5, help="PNG strip: draw every k-th frame (default 5)")
    p.add_argument("--layout", default="side", choices=("side", "overlay"), help="tracks side by side or overlaid")
    add_up_option(p, help="data axis that points up (default: from the root rotation)")
    p.add_argument(
        "--seed-frames",
        type=nonnegative_int,
        default=None,
        help="animation: how many seed frames to play first (default all)",
    )
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from posecast.evaluation.clips import load_clip
    from posecast.viz.render import detect_up, positions_from_rotations, render

    out = Path(args.out)
    if out.suffix.lower() not in (".png", ".gif", ".mp4"):
        raise InputError(f"{out}: output must be .png, .gif or .mp4")
    clip = load_clip(**clip_arguments(args))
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
