"""Argument types that range-check numbers where argparse reads them: ``--fps 0`` or ``--scale nan``
is a one-line usage error naming the option, never a silent default or a nonsense result."""

from __future__ import annotations

import argparse
import math

__all__ = ["UP_CHOICES", "nonnegative_int", "positive_float", "positive_int"]

#: ``--up`` of render and view: "auto" (from the root rotation) or the data axis that points up.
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
