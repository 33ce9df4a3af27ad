"""The one place head names live: ``register_head``, ``list_heads``, ``build_head``.

A head maps a backbone's context ``(..., C)`` to the flat pose of the modelled joints ``(..., K·M)``.
Its options dataclass (if any) becomes the section ``model.<name>`` of the experiment config.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from torch import nn

from posecast.errors import InputError
from posecast.skeleton import REPRESENTATIONS, Skeleton

__all__ = ["HeadEntry", "HeadSpec", "register_head", "list_heads", "head_entry", "build_head", "out_size"]

#: ``build(options, *, context_size, skeleton, rep) -> nn.Module``
Builder = Callable[..., nn.Module]


@dataclass(frozen=True)
class HeadEntry:
    name: str
    build: Builder
    options: type | None  # a frozen dataclass of the head's options, or None


@dataclass(frozen=True)
class HeadSpec:
    """What a backbone is told about its head: the registered name and that head's options."""

    name: str
    options: object | None = None


_HEADS: dict[str, HeadEntry] = {}


def register_head(name: str, *, options: type | None = None) -> Callable[[Builder], Builder]:
    """Function decorator: ``build_head`` calls it for heads named ``name``; a second one is an error."""

    def add(build: Builder) -> Builder:
        if name in _HEADS:
            raise ValueError(f"head {name!r} is already registered")
        if not name.isidentifier():
            raise ValueError(f"head name {name!r} must be an identifier (it names the config section model.{name})")
        _HEADS[name] = HeadEntry(name, build, options)
        return build

    return add


def unregister_head(name: str) -> None:
    """Remove a head (tests that register their own)."""
    del _HEADS[name]


def list_heads() -> list[str]:
    """The registered head names, sorted."""
    return sorted(_HEADS)


def head_entry(name: str) -> HeadEntry:
    try:
        return _HEADS[name]
    except KeyError:
        raise InputError(f"unknown head {name!r}; expected one of {list_heads()}") from None


def build_head(head: HeadSpec | str, *, context_size: int, skeleton: Skeleton, rep: str) -> nn.Module:
    """The head ``head`` names (default options when given by name alone), predicting the ``skeleton``'s
    modelled joints in ``rep``: the major joints' rotations, or for ``"xyz"`` the position joints."""
    if isinstance(head, str):
        head = HeadSpec(head)
    entry = head_entry(head.name)
    options = head.options
    if options is None and entry.options is not None:
        options = entry.options()
    return entry.build(options, context_size=context_size, skeleton=skeleton, rep=rep)


def out_size(skeleton: Skeleton, rep: str) -> int:
    """The flat size a head predicts: modelled joints × values a joint."""
    return len(skeleton.modelled_joints(rep)) * REPRESENTATIONS[rep]
