"""Output layers that map a backbone's context ``(..., C)`` to a flat pose ``(..., K·M)``, and their registry.

Importing this package registers ``dense``, ``linear`` and ``spl``.
"""

from posecast.lazy import lazy_exports

__all__, __getattr__, __dir__ = lazy_exports(
    __name__,
    {
        "posecast.models.heads.dense": (
            "DenseConfig",
            "DenseHead",
            "LinearHead",
        ),
        "posecast.models.heads.registry": (
            "HeadEntry",
            "HeadSpec",
            "build_head",
            "head_entry",
            "list_heads",
            "register_head",
            "unregister_head",
        ),
        "posecast.models.heads.spl": (
            "SPLConfig",
            "SPLHead",
            "SPLTree",
            "SPLVariant",
            "spl_inputs",
        ),
    },
)
