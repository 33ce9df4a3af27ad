"""Output layers that map a backbone's context ``(..., C)`` to a flat pose ``(..., K·M)``, and their registry.

The registry's first read imports ``dense`` (with ``linear``) and ``spl`` (``models.catalog``).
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
