"""``posecast baseline``: score a parameter-free baseline with a protocol's windows."""

from __future__ import annotations

import argparse

from posecast.cli._output import add_protocol_options, add_sampling_options, sampling_options, show_result
from posecast.models.manifest import known_baselines


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "baseline",
        help="score a parameter-free baseline (posecast list models) on a dataset with any protocol",
        description="Score a parameter-free baseline (zero-velocity repeats the last seed pose; constant-velocity "
        "continues its last step) on the protocol's test windows of --data, and print the protocol's table.",
    )
    p.add_argument("name", choices=known_baselines())
    add_protocol_options(
        p, data_help="a prepared store, a raw H3.6M (S1 … S11) or CMU (train/, test/) folder, or 'synthetic'"
    )
    add_sampling_options(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from posecast.api import baseline  # here: --help loads no torch

    result = baseline(
        args.name, protocol=args.protocol, data=args.data, target_frames=args.target_frames, **sampling_options(args)
    )
    return show_result(result, json_path=args.json)
