"""Argument types that range-check numbers where argparse reads them (``--fps 0`` or ``--scale nan``
is a one-line usage error naming the option, never a silent default or a nonsense result), and the
options several commands share."""

from __future__ import annotations

import argparse
import math

__all__ = [
    "UP_CHOICES",
    "add_clip_options",
    "add_up_option",
    "clip_arguments",
    "nonnegative_int",
    "options",
    "positive_float",
    "positive_int",
]

#: the data axis that points up, for the drawing commands
UP_CHOICES = ("auto", "+y", "-y", "+z", "-z", "+x", "-x")


def _number(text: str, kind: type):
    try:
        value = kind(text)
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected {'an integer' if kind is int else 'a number'}, got {text!r}"
        ) from None
    if kind is float and not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"expected a finite number, got {text!r}")
    return value


def positive_int(text: str) -> int:
    value = _number(text, int)
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be at least 1, got {value}")
    return value


def nonnegative_int(text: str) -> int:
    value = _number(text, int)
    if value < 0:
        raise argparse.ArgumentTypeError(f"must not be negative, got {value}")
    return value


def positive_float(text: str) -> float:
    value = _number(text, float)
    if value <= 0:
        raise argparse.ArgumentTypeError(f"must be positive, got {text}")
    return value


def port_number(text: str) -> int:
    value = _number(text, int)
    if not 0 <= value <= 65535:
        raise argparse.ArgumentTypeError(f"must lie in 0..65535 (0: any free port), got {value}")
    return value


def add_up_option(p: argparse.ArgumentParser, *, help: str) -> None:
    p.add_argument("--up", default="auto", choices=UP_CHOICES, help=help)


def add_clip_options(p: argparse.ArgumentParser) -> None:
    """What names a clip (``posecast.evaluation.clips.load_clip``), as render and export take it."""
    from posecast.cli._help import motion_file_help, predictions_fps_help  # here: only the clip commands read them
    from posecast.rotations import REPRESENTATION_SIZES
    from posecast.skeleton import SKELETON_NAMES

    p.add_argument("input", nargs="?", default=None, metavar="INPUT", help=f"{motion_file_help()}, or predictions .npz")
    p.add_argument(
        "--start", type=nonnegative_int, default=0, help="first frame of a motion file (at the reader's rate)"
    )
    p.add_argument(
        "--frames", type=positive_int, default=None, help="number of frames of a motion file (default: to the end)"
    )
    p.add_argument(
        "--sample", type=nonnegative_int, default=0, help="sample index in a predictions file or protocol (default 0)"
    )
    p.add_argument("--skeleton", default=None, choices=SKELETON_NAMES, help="skeleton of a predictions file")
    p.add_argument(
        "--rep", default=None, choices=tuple(REPRESENTATION_SIZES), help="representation (default: inferred)"
    )
    p.add_argument("--fps", type=positive_float, default=None, help=predictions_fps_help())
    p.add_argument("--trans", action="store_true", help="keep the root translation (BVH inputs)")
    p.add_argument("--checkpoint", default=None, metavar="CKPT", help="a checkpoint or run folder to predict with")
    p.add_argument("--protocol", default=None, help="protocol of the sample to predict (with --checkpoint)")
    p.add_argument(
        "--data", default=None, metavar="DIR", help="prepared store or H3.6M folder (with --checkpoint --protocol)"
    )


def options(args: argparse.Namespace, *names: str) -> dict:
    """The parsed options ``names`` as keyword arguments of the API function a command calls."""
    return {name: getattr(args, name) for name in names}


def clip_arguments(args: argparse.Namespace) -> dict:
    """The keyword arguments of ``load_clip`` that :func:`add_clip_options` parsed."""
    names = ("input", "checkpoint", "protocol", "data", "sample", "skeleton", "rep", "fps", "start", "frames", "trans")
    return options(args, *names)
