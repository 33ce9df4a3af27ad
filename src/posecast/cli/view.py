"""``posecast view``: an interactive 3D viewer of predictions in one self-contained HTML file."""

from __future__ import annotations

import argparse

from posecast.cli._args import add_up_option, options, port_number, positive_float, positive_int
from posecast.cli._help import motion_file_help
from posecast.models.manifest import known_baselines
from posecast.rotations import REPRESENTATION_SIZES
from posecast.skeleton import SKELETON_NAMES

__all__ = ["register", "run"]


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "view",
        help="an interactive 3D viewer (one HTML file) of predictions, ground truth and seeds",
        description="Write one self-contained HTML page (works offline, from disk) to turn, scrub and compare "
        "motion. SOURCE: run folders or checkpoints (with --data and --protocol: their predictions on the "
        "protocol's windows), predictions .npz files of 'posecast score' (one model each, same targets; rotations, or "
        "positions in mm as the 3D protocols score them: (N, T, J or P, 3) or flat), "
        f"or motion files (one window each; {motion_file_help()}).",
    )
    p.add_argument(
        "sources", nargs="*", metavar="SOURCE", help="run folder / checkpoint, predictions .npz, or motion file"
    )
    p.add_argument(
        "--baseline",
        action="append",
        default=[],
        choices=known_baselines(),
        metavar="NAME",
        help=f"also show a baseline's prediction ({', '.join(known_baselines())}; with --data; repeatable)",
    )
    p.add_argument("--out", default="view.html", metavar="FILE", help="output .html (default view.html)")
    p.add_argument(
        "--data", default=None, metavar="STORE", help="prepared store or raw H3.6M folder (with checkpoints)"
    )
    p.add_argument("--protocol", default=None, help="protocol of the windows (default: the skeleton's usual one)")
    p.add_argument(
        "--windows",
        type=int,
        default=None,
        metavar="N",
        help="at most N windows, spread over the set (default 256; 16 with K futures a window)",
    )
    p.add_argument(
        "--samples",
        type=positive_int,
        default=None,
        metavar="K",
        help="K futures a window of a stochastic protocol's models, drawn faint (default: the protocol's K)",
    )
    p.add_argument("--skeleton", default=None, choices=SKELETON_NAMES, help="skeleton of predictions files")
    p.add_argument(
        "--rep", default=None, choices=tuple(REPRESENTATION_SIZES), help="representation (default: inferred)"
    )
    p.add_argument(
        "--fps", type=positive_float, default=None, help="frame rate of predictions files (default: the protocol's)"
    )
    add_up_option(p, help="data axis that points up, for files (default: from the root)")
    p.add_argument("--title", default=None, help="page title")
    p.add_argument(
        "--serve", action="store_true", help="also serve the page on localhost and open a browser (Ctrl-C stops)"
    )
    p.add_argument(
        "--port", type=port_number, default=None, metavar="N", help="port of --serve (default 0: any free one)"
    )
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from posecast.errors import InputError
    from posecast.evaluation.viewer import view  # here: --help loads no torch

    if args.port is not None and not args.serve:
        raise InputError(f"--port {args.port}: only --serve uses a port; add --serve or leave --port out")
    names = ("out", "serve", "port", "title", "data", "protocol", "skeleton", "rep", "fps", "windows", "up", "samples")
    view(args.sources, baselines=args.baseline, **options(args, *names))
    return 0
