"""``posecast export bvh``: write a motion file or one sample of a predictions file as BVH (for Blender & co.)."""

from __future__ import annotations

import argparse
from pathlib import Path

import torch

from posecast.cli._args import add_clip_options, clip_arguments, positive_float
from posecast.errors import InputError
from posecast.rotations import rotmat_to_expmap

__all__ = ["register", "run"]


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "export",
        help="export a sequence or a prediction sample to BVH",
        description="Export to BVH. INPUT is a motion file (.bvh; H3.6M .txt/.npz; AMASS .npz) or a predictions "
        ".npz (pred, target (N, T, J·D), optional seed) as 'posecast score' reads it; a prediction is "
        "written after its seed frames. With --checkpoint, the model's prediction of a protocol sample "
        "(--protocol, --data; e.g. a BVH store with --protocol bvh-spl) is written.",
    )
    p.add_argument("format", choices=("bvh",), help="output format")
    add_clip_options(p)
    p.add_argument("--out", required=True, metavar="FILE.bvh")
    p.add_argument(
        "--track", default="prediction", choices=("prediction", "target"), help="which track of a predictions file"
    )
    p.add_argument("--no-seed", action="store_true", help="leave the seed frames out of a prediction")
    p.add_argument(
        "--scale", type=positive_float, default=1.0, help="multiply offsets and positions (thigh units → e.g. cm)"
    )
    p.add_argument("--order", default="ZYX", help="rotation channel order, e.g. ZYX, ZXY, XYZ (default ZYX)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from posecast.data.formats.bvh import write_bvh
    from posecast.evaluation.clips import load_clip

    out = Path(args.out)
    if out.suffix.lower() != ".bvh":
        raise InputError(f"{out}: the output of 'export bvh' must end in .bvh")
    clip = load_clip(**clip_arguments(args))
    label = {"prediction": "prediction", "target": "ground truth"}[args.track]
    if label not in clip.tracks:
        label = next(iter(clip.tracks))  # a motion file has the one track "sequence"
    local = clip.tracks[label]  # (T, J, 3, 3)
    trans = clip.trans.get(label)
    if clip.seed is not None and not args.no_seed:
        local = torch.cat([clip.seed, local], dim=0)
    path = write_bvh(
        out,
        rotmat_to_expmap(local).numpy(),
        skeleton=clip.skeleton,
        fps=clip.fps,
        trans=trans,
        scale=args.scale,
        rotation_order=args.order,
    )
    print(f"wrote {path} ({local.shape[0]} frames at {clip.fps:g} fps)")
    return 0
