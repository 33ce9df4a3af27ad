"""``posecast import simlpe CKPT --out RUN``: another project's released weights as a posecast run folder."""

from __future__ import annotations

import argparse

__all__ = ["register", "run"]


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "import",
        help="turn released weights of another project (siMLPe) into a posecast run folder",
        description="simlpe: siMLPe's H3.6M state_dict (h36m_model_40000.pth, either key naming) becomes a run "
        "of preset h36m3d/simlpe (config.yaml, checkpoints/best.pt) that evaluate, render and report read.",
    )
    p.add_argument("kind", choices=("simlpe",), help="whose weights")
    p.add_argument("checkpoint", metavar="CKPT", help="the released weights file")
    p.add_argument("--out", required=True, metavar="RUN", help="the run folder to write")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from posecast.api import import_model

    path = import_model(args.kind, args.checkpoint, out=args.out)
    print(f"wrote {path}")
    return 0
