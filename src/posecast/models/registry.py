"""The one place model names live: ``register_model``, ``build_model``, ``list_models``."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import fields
from typing import TypeVar

from posecast.errors import InputError
from posecast.models.base import MotionModel
from posecast.models.config import ModelConfig
from posecast.skeleton import Skeleton, get_skeleton

__all__ = ["register_model", "build_model", "list_models"]

_MODELS: dict[str, type[MotionModel]] = {}
M = TypeVar("M", bound=type[MotionModel])


def register_model(name: str) -> Callable[[M], M]:
    """Class decorator: make ``build_model`` build this class for ``cfg.backbone == name``.

    The class is constructed as ``cls(cfg, skeleton=..., rep=...)``. A second class under the same
    name is an error.
    """

    def add(cls: M) -> M:
        if name in _MODELS:
            raise ValueError(f"model {name!r} is already registered (by {_MODELS[name].__qualname__})")
        _MODELS[name] = cls
        cls.model_name = name
        return cls

    return add


def list_models() -> list[str]:
    """The registered backbone names, sorted."""
    return sorted(_MODELS)


def build_model(cfg: ModelConfig | Mapping, *, skeleton: Skeleton | str, rep: str) -> MotionModel:
    """The model ``cfg.backbone`` names, for the ``skeleton``'s major joints in representation ``rep``.

    ``cfg`` may also be a mapping of ``ModelConfig`` fields (e.g. an OmegaConf ``DictConfig``).
    """
    cfg = _as_config(cfg)
    if cfg.backbone not in _MODELS:
        raise InputError(f"unknown model {cfg.backbone!r}; expected one of {list_models()}")
    if isinstance(skeleton, str):
        skeleton = get_skeleton(skeleton)
    return _MODELS[cfg.backbone](cfg, skeleton=skeleton, rep=rep)


def _as_config(cfg: ModelConfig | Mapping) -> ModelConfig:
    if isinstance(cfg, ModelConfig):
        return cfg
    known = {f.name for f in fields(ModelConfig)}
    unknown = sorted(set(cfg.keys()) - known)
    if unknown:
        raise InputError(f"model config: unknown keys {unknown}")
    return ModelConfig(**{key: cfg[key] for key in cfg})
