"""What every options dataclass of a config shares: Enum choices and range rules checked in one place.

A field states its rule once, beside its default (``hidden: int = positive(1024)``); ``check_fields``
(called from ``__post_init__``) enforces every rule, so ``RNNConfig(cell="gru")`` and the OmegaConf
schema (which validates Enum fields itself) accept and refuse the same values, each with a one-line
error naming the key. An Enum field holds its member's plain string once checked: configs travel
in checkpoints, which pickle only plain types (``torch.load(weights_only=True)``).
"""

from __future__ import annotations

import dataclasses
import functools
import math
import typing
from collections.abc import Iterable
from enum import Enum, StrEnum
from typing import ClassVar

from posecast.errors import InputError, check_choice
from posecast.models.registry import options_section

__all__ = [
    "Options",
    "choices",
    "ranged",
    "positive",
    "non_negative",
    "probability",
    "fraction",
    "check_fields",
    "config_section",
]


class Options:
    """Base of the options dataclasses: construction checks every field (``check_fields``).

    Errors name the field's config key: ``model.<name>.<field>`` for the options of a registered model or
    head (the registry knows the section, :func:`~posecast.models.registry.options_section`), else
    ``<section>.<field>`` of the class's own ``section`` (``data``, ``train``, ``eval``).
    """

    section: ClassVar[str] = "options"

    def __post_init__(self):
        check_fields(self, config_section(self))


def config_section(options: Options) -> str:
    """The config key of ``options`` (``model.humanmac``, ``train``): what its error messages name."""
    return options_section(type(options)) or options.section


def choices(name: str, values: Iterable[str]) -> type[StrEnum]:
    """A ``StrEnum`` whose member names equal their values (so OmegaConf reads ``per-sequence`` as it is written)."""
    return StrEnum(name, {value: value for value in values})


def ranged(default, *, low=None, high=None, low_open: bool = False, high_open: bool = False, finite: bool = True):
    """A dataclass field whose value must lie between ``low`` and ``high`` (open ends where asked, NaN never)."""
    rule = {"low": low, "high": high, "low_open": low_open, "high_open": high_open, "finite": finite}
    return dataclasses.field(default=default, metadata={"range": rule})


def positive(default):
    return ranged(default, low=0, low_open=True)


def non_negative(default):
    return ranged(default, low=0)


def probability(default):
    return ranged(default, low=0.0, high=1.0)


def fraction(default):
    """A share in [0, 1), such as a dropout rate."""
    return ranged(default, low=0.0, high=1.0, high_open=True)


def check_fields(obj, section: str) -> None:
    """Enforce the Enum type and range rule of each field of the dataclass ``obj`` (an ``InputError`` naming
    ``section.field``); an Enum field keeps the plain string of its member."""
    hints = _hints(type(obj))
    for f in dataclasses.fields(obj):
        value, kind = getattr(obj, f.name), hints.get(f.name)
        if isinstance(kind, type) and issubclass(kind, Enum):
            check_choice(f"{section}.{f.name}", value, [m.value for m in kind])
            object.__setattr__(obj, f.name, str(kind(value).value))
        rule = f.metadata.get("range")
        if rule is not None:
            _check_range(f"{section}.{f.name}", value, **rule)


@functools.cache
def _hints(cls: type) -> dict:
    return typing.get_type_hints(cls)


def _check_range(key: str, value, *, low, high, low_open, high_open, finite) -> None:
    if finite and isinstance(value, float) and not math.isfinite(value):
        raise InputError(f"{key} must be a finite number, got {value}")
    too_low = low is not None and (value <= low if low_open else value < low)
    too_high = high is not None and (value >= high if high_open else value > high)
    if too_low or too_high:
        if high is None and low == 0:  # the common rules, in words
            raise InputError(f"{key} must {'be positive' if low_open else 'not be negative'}, got {value}")
        raise InputError(f"{key} must lie in {_interval(low, high, low_open, high_open)}, got {value}")


def _interval(low, high, low_open: bool, high_open: bool) -> str:
    if high is None:
        return f"({low:g}, ∞)" if low_open else f"[{low:g}, ∞)"
    return f"{'(' if low_open else '['}{low:g}, {high:g}{')' if high_open else ']'}"
