"""``posecast view``: an interactive 3D viewer of predictions in one self-contained HTML file."""

from __future__ import annotations

import argparse

from posecast.models import list_baselines
from posecast.rotations import REPRESENTATION_SIZES
from posecast.skeleton import SKELETON_NAMES

__all__ = ["register", "run"]

_UP_CHOICES = ("auto", "+y", "-y", "+z", "-z", "+x", "-x")


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "view",
        help="an interactive 3D viewer (one HTML file) of predictions, ground truth and seeds",
        description="Write one self-contained HTML page (works offline, from disk) to turn, scrub and compare "
        "motion. SOURCE: run folders or checkpoints (with --data and --protocol: their predictions on the "
        "protocol's windows), predictions .npz files of 'posecast score' (one model each, same targets), "
        "or motion files (one window each).",
    )
    p.add_argument(
        "sources", nargs="*", metavar="SOURCE", help="run folder / checkpoint, predictions .npz, or motion file"
    )
    p.add_argument(
        "--baseline",
        action="append",
        default=[],
        choices=list_baselines(),
        metavar="NAME",
        help=f"also show a baseline's prediction ({', '.join(list_baselines())}; with --data; repeatable)",
    )
    p.add_argument("--out", default="view.html", metavar="FILE", help="output .html (default view.html)")
    p.add_argument("--data", default=None, metavar="STORE", help="prepared store or H3.6M folder (with checkpoints)")
    p.add_argument("--protocol", default=None, help="protocol of the windows (default: the skeleton's usual one)")
    p.add_argument(
        "--windows", type=int, default=256, metavar="N", help="at most N windows, spread over the set (default 256)"
    )
    p.add_argument("--skeleton", default=None, choices=SKELETON_NAMES, help="skeleton of predictions files")
    p.add_argument(
        "--rep", default="rotmat", choices=tuple(REPRESENTATION_SIZES), help="representation of predictions files"
    )
    p.add_argument("--fps", type=float, default=None, help="frame rate of predictions files (default: the protocol's)")
    p.add_argument(
        "--up", default="auto", choices=_UP_CHOICES, help="data axis that points up, for files (default: from the root)"
    )
    p.add_argument("--title", default=None, help="page title")
    p.add_argument(
        "--serve", action="store_true", help="also serve the page on localhost and open a browser (Ctrl-C stops)"
    )
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from posecast.evaluation.viewer import view

    view(
        args.sources,
        out=args.out,
        serve=args.serve,
        title=args.title,
        data=args.data,
        protocol=args.protocol,
        skeleton=args.skeleton,
        rep=args.rep,
        fps=args.fps,
        windows=args.windows,
        up=args.up,
        baselines=args.baseline,
    )
    return 0
