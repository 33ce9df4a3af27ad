"""``build_model``: a model from its config, above the registry (what a name registers) and the config
(the options chosen): the only module that joins the two."""

from __future__ import annotations

from posecast.errors import InputError
from posecast.models.base import MotionModel
from posecast.models.config import ModelConfig, model_config
from posecast.models.heads.registry import HeadSpec
from posecast.models.registry import model_entry
from posecast.skeleton import Skeleton, get_skeleton

__all__ = ["build_model"]


def build_model(cfg, *, skeleton: Skeleton | str, rep: str) -> MotionModel:
    """The model ``cfg.backbone`` names, for the ``skeleton``'s modelled joints in representation ``rep``.

    ``cfg``: a :class:`~posecast.models.config.ModelConfig` (``model_config(...)``), or a mapping
    of its nested form (e.g. an OmegaConf ``DictConfig``). A representation or a head the model's entry
    does not list is an ``InputError`` naming what it supports.
    """
    if not isinstance(cfg, ModelConfig):
        cfg = model_config(cfg)
    entry = model_entry(cfg.backbone)
    if rep not in entry.representations:
        raise InputError(
            f"model {entry.name!r} supports the representations {list(entry.representations)}, not rep={rep!r}"
        )
    head = str(cfg.head)
    if not entry.supports_head(head):
        raise InputError(f"model {entry.name!r} takes the heads {list(entry.heads)}, not head={head!r}")
    if isinstance(skeleton, str):
        skeleton = get_skeleton(skeleton)
    return entry.cls(cfg.options, head=HeadSpec(head, cfg.head_options), skeleton=skeleton, rep=rep)
