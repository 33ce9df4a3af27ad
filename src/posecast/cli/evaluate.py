"""``posecast evaluate``: score a trained checkpoint with a protocol, as ``posecast score`` reports it."""

from __future__ import annotations

import argparse

from posecast.cli._output import add_protocol_options, show_result
from posecast.evaluation.runner import evaluate_forecaster
from posecast.forecaster import Forecaster

__all__ = ["register", "run"]


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "evaluate",
        help="score a trained checkpoint (or run folder) with a protocol",
        description="Load a checkpoint (or a run folder's best.pt), predict the protocol's test windows of --data "
        "from their seeds, and print the protocol's table; --json writes the `posecast score --json` shape.",
    )
    p.add_argument("checkpoint", metavar="CKPT", help="a checkpoint file, or a run folder (its best.pt)")
    add_protocol_options(p, data_help="a prepared store, or a raw H3.6M (S1 … S11) or CMU (train/, test/) folder")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    forecaster = Forecaster.load(args.checkpoint)
    result = evaluate_forecaster(forecaster, args.data, args.protocol, target_frames=args.target_frames)
    result = {**result, "checkpoint": str(args.checkpoint), "preset": forecaster.meta.get("preset", "")}
    return show_result(result, json_path=args.json)
