"""``posecast export bvh``: write a motion file or one sample of a predictions file as BVH (for Blender & co.)."""

from __future__ import annotations

import argparse

from posecast.cli._args import add_clip_options, clip_arguments, options, positive_float

__all__ = ["register", "run"]


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "export",
        help="export a sequence or a prediction sample to BVH",
        description="Export to BVH. INPUT is a motion file or a predictions "
        ".npz (pred, target (N, T, J·D), optional seed) as 'posecast score' reads it; a prediction is "
        "written after its seed frames. With --checkpoint, the model's prediction of a protocol sample "
        "(--protocol, --data; e.g. a BVH store with --protocol bvh-spl) is written.",
    )
    p.add_argument("format", choices=("bvh",), help="output format")
    add_clip_options(p)
    p.add_argument("--out", required=True, metavar="FILE.bvh")
    p.add_argument(
        "--track", default="prediction", choices=("prediction", "target"), help="which track of a predictions file"
    )
    p.add_argument("--no-seed", action="store_true", help="leave the seed frames out of a prediction")
    p.add_argument(
        "--scale", type=positive_float, default=1.0, help="multiply offsets and positions (thigh units → e.g. cm)"
    )
    p.add_argument("--order", default="ZYX", help="rotation channel order, e.g. ZYX, ZXY, XYZ (default ZYX)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from posecast.evaluation.clips import bvh_path, export_clip, load_clip  # here: --help loads no torch

    bvh_path(args.out)  # before the work of the clip
    clip = load_clip(**clip_arguments(args))
    path, frames = export_clip(clip, args.out, with_seed=not args.no_seed, **options(args, "track", "scale", "order"))
    print(f"wrote {path} ({frames} frames at {clip.fps:g} fps)")
    return 0
