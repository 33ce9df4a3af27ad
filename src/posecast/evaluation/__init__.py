"""Evaluation protocols (amass-spl, h36m-srnn, h36m-256), scoring and tables."""

from posecast.evaluation.protocols import PROTOCOLS, Protocol, get_protocol
from posecast.evaluation.scoring import score, score_rotations, to_local_rotations

__all__ = ["PROTOCOLS", "Protocol", "get_protocol", "score", "score_rotations", "to_local_rotations"]
