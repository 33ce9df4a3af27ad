"""Evaluation: the protocol registry, windows, scoring (rotation metrics and MPJPE), tables and reports."""

from posecast.evaluation.families import FAMILIES, MetricFamily, register_family
from posecast.evaluation.protocols import PROTOCOLS, Protocol, get_protocol, list_protocols, register_protocol
from posecast.evaluation.scoring import score, score_positions, score_rotations, to_positions

__all__ = [
    "FAMILIES",
    "MetricFamily",
    "register_family",
    "PROTOCOLS",
    "Protocol",
    "get_protocol",
    "list_protocols",
    "register_protocol",
    "score",
    "score_positions",
    "score_rotations",
    "to_positions",
]
