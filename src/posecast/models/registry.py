"""The one place model names live: :class:`ModelEntry`, ``register_model``, ``list_models``, ``list_baselines``.

A registration names the model's options dataclass (the config section ``model.<name>``), the
representations and heads it supports, whether it is a parameter-free baseline (``posecast baseline``),
the small options the tests build it with and, for a model whose authors released weights, how
``posecast import`` reads them. All of it stays on the entry: the registered class and its options class
are left as they were written (``options_section`` answers which section an options class fills).

This module is a leaf of types (no torch): the built-in model files, which register themselves, are
imported by :mod:`posecast.models.catalog` on the first read of the registry; ``models.factory`` builds
a model from a config, ``models.config`` composes the config's schema from the registry.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import TYPE_CHECKING, TypeVar

from posecast.errors import unknown_name
from posecast.models.heads.registry import HEADS, check_section_name
from posecast.registry import Registry
from posecast.skeleton.skeleton import REPRESENTATIONS

if TYPE_CHECKING:
    from posecast.models.base import MotionModel

__all__ = [
    "ModelEntry",
    "Importer",
    "MODELS",
    "register_model",
    "unregister_model",
    "model_entry",
    "list_models",
    "list_baselines",
    "baseline_model",
    "options_section",
]

M = TypeVar("M", bound="type[MotionModel]")


@dataclass(frozen=True)
class Importer:
    """How ``posecast import NAME`` turns another project's released weights into a run of ``preset``.

    ``what``: what the file is called in messages; ``load(model, state, *, source, what)`` copies the
    file's state dict onto the built model (an ``InputError`` for a key or shape it does not expect) and
    returns facts about the file for the run's ``imported_from`` (or None); ``numpy_scalars``: the file
    pickles numpy scalars beside the weights (the authors' ``err``), data that ``weights_only`` may read.
    ``read(path)``: the file's state, for a file that is no torch file (None: ``torch.load`` with
    ``weights_only``); ``preset_of(state, *, source)``: the preset of this file, for a model with several releases
    (STARS's HumanEva-I and Human3.6M networks; None: ``preset``, which is also the one the manifest names).
    """

    preset: str
    what: str
    load: Callable[..., dict | None]
    numpy_scalars: bool = False
    read: Callable[[Path], object] | None = None
    preset_of: Callable[[object], str] | None = None


@dataclass(frozen=True)
class ModelEntry:
    """One registered model.

    ``options``: a frozen dataclass of the model's options, or None (nothing to choose); ``heads``: the
    head names it can be built with (None: every registered head); ``baseline``: parameter-free,
    ``posecast baseline`` runs it and training only evaluates it; ``tiny``: option values of a small
    model, what the tests build every backbone × head with; ``importer``: its released weights (or None).
    """

    name: str
    cls: type[MotionModel]
    options: type | None
    representations: tuple[str, ...]
    baseline: bool = False
    heads: tuple[str, ...] | None = None
    tiny: Mapping[str, object] = field(default_factory=dict)
    importer: Importer | None = None

    @property
    def baseline_name(self) -> str:
        """The command-line name of a baseline (``zero_velocity`` → ``zero-velocity``)."""
        return self.name.replace("_", "-")

    def supports_head(self, head: str) -> bool:
        return self.heads is None or head in self.heads


def _check_model_name(name: str) -> None:
    check_section_name("model", name)
    if name in HEADS.registered():
        raise ValueError(f"model name {name!r} is a head's: both name a section model.{name}")


#: the registered models; the first read imports the built-in ones (:mod:`posecast.models.catalog`)
MODELS: Registry[ModelEntry] = Registry("model", builtins=("posecast.models.catalog",), check_name=_check_model_name)


def register_model(
    name: str,
    *,
    options: type | None = None,
    representations: tuple[str, ...] = tuple(REPRESENTATIONS),
    baseline: bool = False,
    heads: tuple[str, ...] | None = None,
    tiny: Mapping[str, object] | None = None,
    importer: Importer | None = None,
) -> Callable[[M], M]:
    """Class decorator: ``build_model`` builds this class for ``backbone: name``.

    The class is constructed as ``cls(options, head=HeadSpec, skeleton=..., rep=...)``, ``options``
    an instance of ``options`` (None without). Building it in a representation outside
    ``representations``, or with a head outside ``heads``, is an ``InputError``. A second class under
    the same name is an error. The class itself is returned unchanged.
    """
    unknown = sorted(set(representations) - set(REPRESENTATIONS))
    if unknown:
        raise ValueError(f"model {name!r}: unknown representations {unknown}")

    def add(cls: M) -> M:
        entry = ModelEntry(
            name,
            cls,
            options,
            tuple(representations),
            baseline=baseline,
            heads=None if heads is None else tuple(heads),
            tiny=MappingProxyType(dict(tiny or {})),
            importer=importer,
        )
        MODELS.add(name, entry)
        return cls

    return add


def unregister_model(name: str) -> None:
    """Forget ``name`` (tests that register their own models remove them after)."""
    MODELS.remove(name)


def list_models() -> list[str]:
    """The registered model names, sorted."""
    return MODELS.names()


def model_entry(name: str) -> ModelEntry:
    """The registration of ``name``; an unknown name is an ``InputError`` listing the registered ones."""
    return MODELS[name]


def list_baselines() -> list[str]:
    """The command-line names of the registered baselines (``zero-velocity``, ``constant-velocity``), sorted."""
    return sorted(e.baseline_name for e in MODELS.values() if e.baseline)


def baseline_model(name: str) -> str:
    """The registered model a baseline's command-line name runs."""
    for entry in MODELS.values():
        if entry.baseline and entry.baseline_name == name:
            return entry.name
    raise unknown_name("baseline", name, list_baselines())


def options_section(cls: type) -> str | None:
    """``model.<name>``, the config section whose options ``cls`` is (a registered model's or head's), else None.

    Asked of the entries registered so far (an options class is constructed after its module registered it).
    """
    for registry in (MODELS, HEADS):
        for name, entry in registry.registered().items():
            if entry.options is cls:
                return f"model.{name}"
    return None
