"""``posecast baseline``: score a parameter-free baseline with a protocol's windows."""

from __future__ import annotations

import argparse

from posecast.api import BASELINES, baseline
from posecast.cli._output import show_result
from posecast.evaluation import PROTOCOLS


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("baseline", help="score a baseline (zero-velocity) on a dataset with a protocol")
    p.add_argument("name", choices=sorted(BASELINES))
    p.add_argument("--protocol", required=True, help=f"one of {', '.join(PROTOCOLS)}")
    p.add_argument("--data", required=True, metavar="DIR", help="a prepared store, a raw H3.6M folder (S1 … S11), or 'synthetic'")
    p.add_argument("--target-frames", type=int, default=None, help="frames to predict (default: the protocol's)")
    p.add_argument("--json", default=None, metavar="OUT", help="also write the result as JSON")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    result = baseline(args.name, protocol=args.protocol, data=args.data, target_frames=args.target_frames)
    return show_result(result, json_path=args.json)
