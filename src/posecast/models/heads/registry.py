"""The one place head names live: ``register_head``, ``list_heads``, ``build_head``.

A head maps a backbone's context ``(..., C)`` to the flat pose of the modelled joints ``(..., K·M)``.
Its options dataclass (if any) becomes the section ``model.<name>`` of the experiment config. The
built-in head files (``models.manifest.head_modules``) are imported when the registry is first read.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from torch import nn

from posecast.models.catalog import Catalog
from posecast.models.manifest import head_modules
from posecast.skeleton import REPRESENTATIONS, Skeleton

__all__ = ["HeadEntry", "HeadSpec", "register_head", "list_heads", "head_entry", "build_head", "out_size"]

#: ``build(options, *, context_size, skeleton, rep) -> nn.Module``
Builder = Callable[..., nn.Module]


@dataclass(frozen=True)
class HeadEntry:
    name: str
    build: Builder
    options: type | None  # a frozen dataclass of the head's options, or None
    loss: str  # the loss a backbone with this head trains with by default (a key of training.losses.LOSSES)


@dataclass(frozen=True)
class HeadSpec:
    """What a backbone is told about its head: the registered name and that head's options."""

    name: str
    options: object | None = None

    @property
    def loss(self) -> str:
        return head_entry(self.name).loss


_HEADS: Catalog[HeadEntry] = Catalog("head", builtins=head_modules)


def register_head(name: str, *, options: type | None = None, loss: str = "mse") -> Callable[[Builder], Builder]:
    """Function decorator: ``build_head`` calls it for heads named ``name``; a second one is an error.
    ``loss``: the default loss of a backbone with this head (the SPL's per-joint ``joint_wise``)."""

    def add(build: Builder) -> Builder:
        _HEADS.add(name, HeadEntry(name, build, options, loss))
        if options is not None:
            options.section = f"model.{name}"
        return build

    return add


def unregister_head(name: str) -> None:
    """Forget ``name`` (tests that register their own heads remove them after)."""
    _HEADS.loaded().remove(name)


def list_heads() -> list[str]:
    """The registered head names, sorted."""
    return _HEADS.loaded().names()


def head_entry(name: str) -> HeadEntry:
    """The registration of ``name``; an unknown name is an ``InputError`` listing the registered ones."""
    return _HEADS.loaded()[name]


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
