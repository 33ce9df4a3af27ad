"""Output layers that map a backbone's context ``(..., C)`` to a flat pose ``(..., K·M)``, and their registry.

Importing this package registers ``dense``, ``linear`` and ``spl``.
"""

from posecast.models.heads.dense import DenseConfig, DenseHead, LinearHead
from posecast.models.heads.registry import (
    HeadEntry,
    HeadSpec,
    build_head,
    head_entry,
    list_heads,
    register_head,
    unregister_head,
)
from posecast.models.heads.spl import SPLConfig, SPLHead, SPLTree, SPLVariant, spl_inputs

__all__ = [
    "DenseHead",
    "DenseConfig",
    "LinearHead",
    "SPLHead",
    "SPLConfig",
    "SPLVariant",
    "SPLTree",
    "spl_inputs",
    "HeadEntry",
    "HeadSpec",
    "build_head",
    "head_entry",
    "list_heads",
    "register_head",
    "unregister_head",
]
