"""The one place model names live: ``register_model``, ``build_model``, ``list_models``, ``list_baselines``.

A registration names the model's options dataclass (the config section ``model.<name>``), the
representations it supports and whether it is a parameter-free baseline (``posecast baseline``). The
built-in model files (``models.manifest.model_modules``) are imported when the registry is first read.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TypeVar

from posecast.errors import InputError, unknown_name
from posecast.models.base import MotionModel
from posecast.models.catalog import Catalog
from posecast.models.heads.registry import HeadSpec, list_heads
from posecast.models.manifest import model_modules
from posecast.skeleton import REPRESENTATIONS, Skeleton, get_skeleton

__all__ = [
    "ModelEntry",
    "register_model",
    "unregister_model",
    "model_entry",
    "build_model",
    "list_models",
    "list_baselines",
    "baseline_model",
]

M = TypeVar("M", bound=type[MotionModel])


def _reserved() -> set[str]:
    """Names a section of ``model`` cannot take: its two choices and ModelConfig's own attributes."""
    from posecast.models.config import ModelConfig

    return {"backbone", "head", *dir(ModelConfig), *list_heads()}


@dataclass(frozen=True)
class ModelEntry:
    name: str
    cls: type[MotionModel]
    options: type | None  # a frozen dataclass of the model's options, or None (nothing to choose)
    representations: tuple[str, ...]
    baseline: bool  # parameter-free: ``posecast baseline`` runs it, training only evaluates it

    @property
    def baseline_name(self) -> str:
        """The command-line name of a baseline (``zero_velocity`` → ``zero-velocity``)."""
        return self.name.replace("_", "-")


_MODELS: Catalog[ModelEntry] = Catalog("model", builtins=model_modules)


def register_model(
    name: str,
    *,
    options: type | None = None,
    representations: tuple[str, ...] = tuple(REPRESENTATIONS),
    baseline: bool = False,
) -> Callable[[M], M]:
    """Class decorator: ``build_model`` builds this class for ``backbone: name``.

    The class is constructed as ``cls(options, head=HeadSpec, skeleton=..., rep=...)``, ``options``
    an instance of ``options`` (None without). Building it in a representation outside
    ``representations`` is an ``InputError``. A second class under the same name is an error.
    """

    def add(cls: M) -> M:
        unknown = sorted(set(representations) - set(REPRESENTATIONS))
        if unknown:
            raise ValueError(f"model {name!r}: unknown representations {unknown}")
        _MODELS.add(name, ModelEntry(name, cls, options, tuple(representations), baseline), taken=_reserved())
        if options is not None:
            options.section = f"model.{name}"
        cls.model_name = name
        return cls

    return add


def unregister_model(name: str) -> None:
    """Forget ``name`` (tests that register their own models remove them after)."""
    _MODELS.loaded().remove(name)


def list_models() -> list[str]:
    """The registered model names, sorted."""
    return _MODELS.loaded().names()


def model_entry(name: str) -> ModelEntry:
    """The registration of ``name``; an unknown name is an ``InputError`` listing the registered ones."""
    return _MODELS.loaded()[name]


def list_baselines() -> list[str]:
    """The command-line names of the registered baselines (``zero-velocity``, ``constant-velocity``), sorted."""
    return sorted(e.baseline_name for e in _MODELS.loaded().values() if e.baseline)


def baseline_model(name: str) -> str:
    """The registered model a baseline's command-line name runs."""
    for entry in _MODELS.loaded().values():
        if entry.baseline and entry.baseline_name == name:
            return entry.name
    raise unknown_name("baseline", name, list_baselines())


def build_model(cfg, *, skeleton: Skeleton | str, rep: str) -> MotionModel:
    """The model ``cfg.backbone`` names, for the ``skeleton``'s modelled joints in representation ``rep``.

    ``cfg``: a :class:`~posecast.models.config.ModelConfig` (``model_config(...)``), or a mapping
    of its nested form (e.g. an OmegaConf ``DictConfig``).
    """
    from posecast.models.config import ModelConfig, model_config

    if not isinstance(cfg, ModelConfig):
        cfg = model_config(cfg)
    entry = model_entry(cfg.backbone)
    if rep not in entry.representations:
        raise InputError(
            f"model {entry.name!r} supports the representations {list(entry.representations)}, not rep={rep!r}"
        )
    if isinstance(skeleton, str):
        skeleton = get_skeleton(skeleton)
    return entry.cls(cfg.options, head=HeadSpec(str(cfg.head), cfg.head_options), skeleton=skeleton, rep=rep)
