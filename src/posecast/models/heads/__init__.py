"""Output layers that map a backbone's context ``(..., C)`` to a flat pose ``(..., K·M)``."""

from __future__ import annotations

from torch import nn

from posecast.models.config import ModelConfig
from posecast.models.heads.dense import DenseHead, LinearHead
from posecast.models.heads.spl import SPLHead, spl_inputs
from posecast.skeleton import REPRESENTATIONS, Skeleton

__all__ = ["DenseHead", "LinearHead", "SPLHead", "spl_inputs", "build_head"]


def build_head(cfg: ModelConfig, *, context_size: int, skeleton: Skeleton, rep: str) -> nn.Module:
    """The head ``cfg.head`` names, predicting the ``skeleton``'s modelled joints in ``rep``: the major
    joints' rotations, or for ``"xyz"`` the position joints, the SPL following their tree."""
    joint_size = REPRESENTATIONS[rep]
    out_size = len(skeleton.modelled_joints(rep)) * joint_size
    if cfg.head == "dense":
        return DenseHead(context_size, out_size, hidden=cfg.head_hidden)
    if cfg.head == "linear":
        return LinearHead(context_size, out_size)
    inputs = spl_inputs(
        skeleton.modelled_parents(rep), variant=cfg.spl_variant, tree=cfg.spl_tree, seed=cfg.spl_tree_seed
    )
    return SPLHead(context_size, inputs=inputs, joint_size=joint_size, hidden=cfg.spl_hidden)
