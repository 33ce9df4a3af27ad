"""``posecast windows``: write the windows a protocol scores, for a model outside posecast to predict."""

from __future__ import annotations

import argparse

from posecast.cli._args import positive_int
from posecast.evaluation import PROTOCOLS

HELP = "write the windows a protocol scores (seeds, targets, actions) for a model of another codebase"


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "windows",
        help=HELP,
        description="Write the protocol's test windows of --data to an .npz: 'seed' and 'target' as `posecast score` "
        "takes them (rotation protocols: exp-map rows (N, T, K·3) of the major joints; 3D protocols: positions in mm "
        "(N, T, J, 3) of every joint), 'actions', 'sequences', 'starts' (first seed frame) and 'fingerprint'. "
        "Save your predictions as 'pred' beside 'target', 'actions', 'seed' and 'fingerprint', and `posecast score` "
        "checks that the targets are the protocol's.",
    )
    p.add_argument("--protocol", required=True, help=f"one of {', '.join(PROTOCOLS)}")
    p.add_argument(
        "--data", required=True, metavar="DIR", help="a prepared store, a raw H3.6M or CMU folder, or 'synthetic'"
    )
    p.add_argument("--out", required=True, metavar="FILE.npz", help="the windows file to write")
    p.add_argument(
        "--target-frames", type=positive_int, default=None, help="frames to predict (default: the protocol's)"
    )
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from posecast.api import windows  # here: --help loads no torch

    result = windows(args.protocol, data=args.data, out=args.out, target_frames=args.target_frames)
    print(
        f"wrote {args.out}: {len(result.target)} windows of {result.protocol} ({result.unit}), "
        f"seed {tuple(result.seed.shape)}, target {tuple(result.target.shape)}, fingerprint {result.fingerprint}"
    )
    return 0
