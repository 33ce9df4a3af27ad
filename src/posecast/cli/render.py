"""``posecast render``: draw a motion file, a sample of a predictions file, or a checkpoint's prediction.

Outputs by suffix: ``.png`` (a Fig. 7-style strip), ``.gif`` or ``.mp4`` (an animation; MP4 needs ffmpeg).
"""

from __future__ import annotations

import argparse

from posecast.cli._args import add_clip_options, add_up_option, clip_arguments, nonnegative_int, options, positive_int

__all__ = ["register", "run"]


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "render",
        help="draw a sequence, a prediction sample or a checkpoint's prediction as PNG, GIF or MP4",
        description="Render skeletons. INPUT is a motion file or a "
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
    from posecast.evaluation.clips import load_clip, render_clip, render_path  # here: --help loads no torch

    render_path(args.out)  # before the work of the clip
    clip = load_clip(**clip_arguments(args))
    path = render_clip(clip, args.out, **options(args, "layout", "up", "every", "seed_frames"))
    print(f"wrote {path}")
    return 0
