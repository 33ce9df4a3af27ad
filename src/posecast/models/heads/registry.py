"""The one place head names live: ``register_head``, ``list_heads``, ``build_head``.

A head maps a backbone's context ``(..., C)`` to the flat pose of the modelled joints ``(..., K·M)``.
Its options dataclass (if any) is the section ``model.<name>`` of the experiment config. The built-in
head files register themselves and are imported by :mod:`posecast.models.catalog` on the registry's
first read; this module is a leaf of types (no torch).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import TYPE_CHECKING

from posecast.registry import Registry
from posecast.skeleton.skeleton import REPRESENTATIONS, Skeleton

if TYPE_CHECKING:
    from torch import nn

__all__ = [
    "HeadEntry",
    "HeadSpec",
    "HEADS",
    "SECTION_RESERVED",
    "check_section_name",
    "register_head",
    "unregister_head",
    "list_heads",
    "head_entry",
    "build_head",
    "out_size",
]

#: ``build(options, *, context_size, skeleton, rep) -> nn.Module``
Builder = Callable[..., "nn.Module"]

#: names a section of ``model`` cannot take: the two choices and ``ModelConfig``'s own attributes
#: (``tests/models/test_models.py`` checks that this lists every public attribute of ``ModelConfig``)
SECTION_RESERVED = frozenset({"backbone", "head", "options", "head_options", "to_dict", "section"})


def check_section_name(kind: str, name: str) -> None:
    """A model's or head's name also names its config section ``model.<name>``: an identifier, not reserved."""
    if not name.isidentifier() or name.startswith("_") or name in SECTION_RESERVED:
        raise ValueError(f"{kind} name {name!r} cannot name the config section model.{name}")


@dataclass(frozen=True)
class HeadEntry:
    """One registered head: its builder, its options dataclass (or None), the loss a backbone with this head
    trains with by default (a key of ``training.losses.LOSSES``) and ``tiny``, option values of a small head
    (what the tests build it with)."""

    name: str
    build: Builder
    options: type | None
    loss: str = "mse"
    tiny: Mapping[str, object] = field(default_factory=dict)


@dataclass(frozen=True)
class HeadSpec:
    """What a backbone is told about its head: the registered name and that head's options."""

    name: str
    options: object | None = None

    @property
    def loss(self) -> str:
        return head_entry(self.name).loss


def _check_head_name(name: str) -> None:
    check_section_name("head", name)


#: the registered heads; the first read imports the built-in ones (:mod:`posecast.models.catalog`)
HEADS: Registry[HeadEntry] = Registry("head", builtins=("posecast.models.catalog",), check_name=_check_head_name)


def register_head(
    name: str, *, options: type | None = None, loss: str = "mse", tiny: Mapping[str, object] | None = None
) -> Callable[[Builder], Builder]:
    """Function decorator: ``build_head`` calls it for heads named ``name``; a second one is an error.
    ``loss``: the default loss of a backbone with this head (the SPL's per-joint ``joint_wise``). The
    function itself is returned unchanged."""

    def add(build: Builder) -> Builder:
        HEADS.add(name, HeadEntry(name, build, options, loss, MappingProxyType(dict(tiny or {}))))
        return build

    return add


def unregister_head(name: str) -> None:
    """Forget ``name`` (tests that register their own heads remove them after)."""
    HEADS.remove(name)


def list_heads() -> list[str]:
    """The registered head names, sorted."""
    return HEADS.names()


def head_entry(name: str) -> HeadEntry:
    """The registration of ``name``; an unknown name is an ``InputError`` listing the registered ones."""
    return HEADS[name]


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
