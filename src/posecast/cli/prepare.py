"""``posecast prepare DATASET --raw DIR --out DIR``: build a training store from a raw dataset folder."""

from __future__ import annotations

import argparse

from posecast.cli._args import options, positive_float

__all__ = ["register"]


def register(subparsers) -> None:
    parser = subparsers.add_parser(
        "prepare",
        help="convert a raw dataset folder into a memory-mapped training store",
        description="Convert every motion file of a raw dataset folder (original formats and .npz copies) into "
        "a prepared store: poses.npy (all frames), trans.npy, index.json. Written atomically.",
    )
    parser.add_argument(
        "dataset", metavar="DATASET", help="h36m | amass | cmu | bvh (a folder of BVH files sharing one skeleton)"
    )
    parser.add_argument("--raw", required=True, metavar="DIR", help="the raw dataset folder")
    parser.add_argument(
        "--out", required=True, metavar="DIR", help="the store folder to write (an existing store is replaced)"
    )
    parser.add_argument(
        "--splits", metavar="DIR", help="AMASS, BVH: folder with training/validation/test_fnames.txt (SPL's lists)"
    )
    parser.add_argument("--seed", type=int, default=0, help="salt of the deterministic hash split (default 0)")
    parser.add_argument(
        "--source-fps",
        type=positive_float,
        default=None,
        help="AMASS: source frame rate of files that store none (default 120)",
    )
    parser.add_argument(
        "--fps",
        type=positive_float,
        default=None,
        help="BVH: frame rate of the store (default 60; 120 Hz keeps every 2nd frame)",
    )
    parser.add_argument(
        "--major-joints",
        default=None,
        metavar="A,B,...",
        help="BVH: comma-separated joints the models predict (default every joint but the root)",
    )
    parser.add_argument(
        "--unit-joint",
        default=None,
        metavar="NAME",
        help="BVH: the knee joint whose OFFSET (the thigh) is the length unit (default: found by name)",
    )
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from posecast.data.prepare import prepare  # imported on use: `posecast --help` stays fast

    majors = None if args.major_joints is None else [n.strip() for n in args.major_joints.split(",") if n.strip()]
    names = ("raw", "out", "splits", "seed", "source_fps", "fps", "unit_joint")
    report = prepare(args.dataset, major_joints=majors, progress=not args.no_progress, **options(args, *names))
    for line in report.lines():
        print(line)
    return 0
