"""What the scoring commands share: their protocol options, and printing (and writing) the result."""

from __future__ import annotations

import argparse

from posecast.cli._args import nonnegative_int, positive_int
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


#: the options of K futures a window (the stochastic protocols, docs/protocols/stochastic.md), as the API names them
SAMPLING_OPTIONS = ("samples", "seed", "fid_classifier", "fid_state", "fid_draws")


def add_sampling_options(p: argparse.ArgumentParser, *, predicts: bool = True) -> None:
    """--samples, --seed (``predicts``: the command draws futures) and --fid-classifier, --fid-state, --fid-draws:
    options of the stochastic protocols (humaneva-dlow, h36m-dlow), refused by the others."""
    group = p.add_argument_group("stochastic protocols (K futures a window)")
    if predicts:
        group.add_argument(
            "--samples",
            type=positive_int,
            default=None,
            metavar="K",
            help="futures a window (default: the protocol's, 50; a result at another K says so in its label)",
        )
        group.add_argument(
            "--seed",
            type=nonnegative_int,
            default=None,
            metavar="S",
            help="the seed of the models' noise (default 0; the result records it): the same seed, the same futures",
        )
    group.add_argument(
        "--fid-classifier",
        default=None,
        metavar="FILE",
        help="BeLFusion's action classifier (h36m_classifier.pth, not redistributable): also score FID (h36m-dlow)",
    )
    group.add_argument(
        "--fid-state",
        default=None,
        metavar="STATE",
        help="the classifier GRU's initial state: random (BeLFusion's protocol, seeded; default) or zeros (a variant)",
    )
    group.add_argument(
        "--fid-draws",
        type=positive_int,
        default=None,
        metavar="N",
        help="FID draws of the random initial state, seeds 0 … N − 1 (default 3): their mean and spread",
    )


def sampling_options(args: argparse.Namespace) -> dict:
    """The stochastic options given on the command line (None: not given), as keyword arguments."""
    return {name: getattr(args, name) for name in SAMPLING_OPTIONS if getattr(args, name, None) is not None}
