"""What the scoring commands share: their protocol options, and printing (and writing) the result."""

from __future__ import annotations

import argparse

from posecast.cli._args import positive_int
from posecast.evaluation import PROTOCOLS
from posecast.evaluation.tables import format_result
from posecast.fileio import write_json


def show_result(result: dict, *, json_path: str | None) -> int:
    if json_path:  # first: a file that cannot be written fails the command before it reports success
        write_json(json_path, result)
    print(format_result(result), end="")
    return 0


def add_protocol_options(p: argparse.ArgumentParser, *, data_help: str) -> None:
    """--protocol, --data, --target-frames and --json, as baseline and evaluate take them."""
    p.add_argument("--protocol", required=True, help=f"one of {', '.join(PROTOCOLS)}")
    p.add_argument("--data", required=True, metavar="DIR", help=data_help)
    p.add_argument(
        "--target-frames", type=positive_int, default=None, help="frames to predict (default: the protocol's)"
    )
    p.add_argument("--json", default=None, metavar="OUT", help="also write the result as JSON")
