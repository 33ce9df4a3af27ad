"""``posecast import {simlpe,ltd,hisrep} CKPT --out RUN``: released weights of another project as a run folder."""

from __future__ import annotations

import argparse

from posecast.models.manifest import known_importers

__all__ = ["register", "run"]


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "import",
        help="turn released weights of another project (siMLPe, LTD, HisRepItself) into a posecast run folder",
        description="simlpe: siMLPe's H3.6M state_dict (h36m_model_40000.pth, either key naming) becomes a run "
        "of preset h36m3d/simlpe; ltd, hisrep: the authors' ckpt_best.pth.tar (state_dict inside, DataParallel's "
        "module. keys too) a run of h36m3d/ltd or h36m3d/hisrep. Each run (config.yaml, checkpoints/best.pt) is "
        "read by evaluate, render, view and report. Files load with weights_only: nothing in them runs.",
    )
    p.add_argument("kind", choices=tuple(known_importers()), help="whose weights")
    p.add_argument("checkpoint", metavar="CKPT", help="the released weights file")
    p.add_argument("--out", required=True, metavar="RUN", help="the run folder to write")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from posecast.api import import_model  # here: --help loads no torch

    path = import_model(args.kind, args.checkpoint, out=args.out)
    print(f"wrote {path}")
    return 0
