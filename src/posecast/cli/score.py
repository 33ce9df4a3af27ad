"""``posecast score``: score predictions from any model or codebase with an exact protocol."""

from __future__ import annotations

import argparse

from posecast.cli._help import raw_rows_help
from posecast.cli._output import add_sampling_options, sampling_options, show_result
from posecast.evaluation import PROTOCOLS
from posecast.rotations import REPRESENTATION_SIZES
from posecast.skeleton import SKELETON_NAMES


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "score",
        help="score predictions (an .npz with pred and target) with a protocol",
        description="Score predictions. The .npz holds 'pred' and 'target' of shape (N, T, J·D) and, "
        "optionally, 'actions' (N,) of action names, 'seed' (N, Ts, J·D), the true seed frames (cmu-euler-8's "
        "Euler mask spans them), and 'fingerprint', carried on from `posecast windows`: the targets are then "
        "checked against it. A dataset's raw exp-map rows (root position and every joint: "
        f"{raw_rows_help()} values a frame) are accepted as they are "
        "(the representation is inferred from the values a frame). A stochastic protocol (humaneva-dlow, "
        "h36m-dlow) takes 'pred' (windows, K, frames, joints, 3) in metres — the scored joints root-relative, or "
        "every joint with the root — beside 'target', 'seed', 'subjects', 'sequences', 'starts' and 'fingerprint' "
        "as `posecast windows` wrote them (or --data STORE).",
    )
    p.add_argument("--protocol", required=True, help=f"one of {', '.join(PROTOCOLS)}")
    p.add_argument("--pred", required=True, metavar="FILE.npz")
    p.add_argument("--skeleton", default=None, help=f"one of {', '.join(SKELETON_NAMES)} (default: the protocol's)")
    p.add_argument(
        "--rep",
        default=None,
        help=f"one of {', '.join(REPRESENTATION_SIZES)} (default: inferred from the values a frame)",
    )
    p.add_argument(
        "--data",
        default=None,
        metavar="DIR",
        help="a store (or raw folder) to cut the protocol's windows from and check the targets against",
    )
    p.add_argument("--json", default=None, metavar="OUT", help="also write the result as JSON")
    add_sampling_options(p, predicts=False)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from posecast.api import score_file  # here: --help loads no torch

    result = score_file(
        args.pred,
        protocol=args.protocol,
        skeleton=args.skeleton,
        rep=args.rep,
        data=args.data,
        **sampling_options(args),
    )
    return show_result(result, json_path=args.json)
