"""``posecast`` command line: one module per sub-command, each with ``register(subparsers)``."""

from __future__ import annotations

import argparse
import importlib
import sys
import warnings

from posecast.errors import InputError

__all__ = ["main"]

# One entry per sub-command module in this package; each defines register(subparsers), which adds
# its parser and sets ``func(args) -> int``.
COMMAND_MODULES = ("score", "baseline", "prepare", "render", "export", "train", "evaluate", "list_cmd", "report", "demo")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="posecast", description="3D human motion prediction with structured prediction layers")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name in COMMAND_MODULES:
        importlib.import_module(f"posecast.cli.{name}").register(sub)
    return parser


def _one_line_warning(message, category, filename, lineno, file=None, line=None) -> str:
    return f"posecast: warning: {message}\n"


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    warnings.formatwarning = _one_line_warning
    try:
        return int(args.func(args) or 0)
    except (InputError, FileNotFoundError) as err:
        print(f"posecast {args.command}: error: {err}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"posecast {args.command}: interrupted", file=sys.stderr)
        return 130
