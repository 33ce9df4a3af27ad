"""Evaluation: the protocol, family and sampler registries, windows, scoring (rotation metrics, MPJPE, K futures a
window), tables and reports."""

from posecast.lazy import lazy_exports

__all__, __getattr__, __dir__ = lazy_exports(
    __name__,
    {
        "posecast.evaluation.families": (
            "FAMILIES",
            "MetricFamily",
            "register_family",
        ),
        "posecast.evaluation.futures": (
            "WindowFutures",
            "window_futures",
        ),
        "posecast.evaluation.protocols": (
            "PROTOCOLS",
            "Protocol",
            "StochasticSettings",
            "get_protocol",
            "list_protocols",
        ),
        "posecast.evaluation.resolve": (
            "criterion_of",
            "family_of",
            "register_protocol",
            "sampler_of",
            "table_of",
        ),
        "posecast.evaluation.samplers": (
            "SAMPLERS",
            "Sampler",
            "register_sampler",
        ),
        "posecast.evaluation.scoring": (
            "score",
            "score_positions",
            "score_rotations",
            "to_positions",
        ),
    },
)
