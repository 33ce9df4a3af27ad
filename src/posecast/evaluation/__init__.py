"""Evaluation: the protocol registry, windows, scoring (rotation metrics and MPJPE), tables and reports."""

from posecast.lazy import lazy_exports

__all__, __getattr__, __dir__ = lazy_exports(
    __name__,
    {
        "posecast.evaluation.families": (
            "FAMILIES",
            "MetricFamily",
            "register_family",
        ),
        "posecast.evaluation.protocols": (
            "PROTOCOLS",
            "Protocol",
            "get_protocol",
            "list_protocols",
            "register_protocol",
        ),
        "posecast.evaluation.scoring": (
            "score",
            "score_positions",
            "score_rotations",
            "to_positions",
        ),
    },
)
