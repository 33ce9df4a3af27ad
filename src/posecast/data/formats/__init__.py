"""One reader per original motion format; each returns a :class:`~posecast.data.motion.Motion`.

Each format module registers its :class:`~posecast.data.datasets.Dataset` entry; importing this package
loads none of them (``posecast.lazy``): :mod:`posecast.data.catalog` imports the built-in ones.
"""

from posecast.lazy import lazy_exports

__all__, __getattr__, __dir__ = lazy_exports(
    __name__,
    {
        "posecast.data.formats.amass": ("read_amass",),
        "posecast.data.formats.cmu": ("read_cmu", "read_cmu_rows"),
        "posecast.data.formats.h36m": ("H36M_ACTIONS", "parse_h36m_name", "read_h36m", "read_h36m_rows"),
    },
)
