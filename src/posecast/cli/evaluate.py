"""``posecast evaluate``: score a trained checkpoint with a protocol, as ``posecast score`` reports it."""

from __future__ import annotations

import argparse

from posecast.cli._output import show_result
from posecast.evaluation import PROTOCOLS
from posecast.forecaster import Forecaster
from posecast.training.experiment import evaluate_forecaster

__all__ = ["register", "run"]


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("evaluate", help="score a trained checkpoint (or run folder) with a protocol")
    p.add_argument("checkpoint", metavar="CKPT", help="a checkpoint file, or a run folder (its best.pt)")
    p.add_argument("--protocol", required=True, help=f"one of {', '.join(PROTOCOLS)}")
    p.add_argument("--data", required=True, metavar="DIR", help="a prepared store, or a raw H3.6M folder (S1 … S11)")
    p.add_argument("--target-frames", type=int, default=None, help="frames to predict (default: the protocol's)")
    p.add_argument("--json", default=None, metavar="OUT", help="also write the result as JSON")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    forecaster = Forecaster.load(args.checkpoint)
    result = evaluate_forecaster(forecaster, args.data, args.protocol, target_frames=args.target_frames)
    result = {**result, "checkpoint": str(args.checkpoint), "preset": forecaster.meta.get("preset", "")}
    return show_result(result, json_path=args.json)
