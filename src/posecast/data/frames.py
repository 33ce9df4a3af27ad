"""Milliseconds and frames: the one conversion, with one rounding rule.

Target frame ``i`` (1-based: the first predicted frame is 1) is shown ``i · 1000 / fps`` ms after the last
seed frame; a horizon of ``ms`` milliseconds is frame ``ms · fps / 1000``. Both round to the nearest whole
number, halves to even (Python's :func:`round`), the rule every table and figure has printed with.
"""

from __future__ import annotations

__all__ = ["ms_at_frame", "frames_at_ms", "frame_times_ms"]


def frame_times_ms(frame: float, fps: float) -> float:
    """The exact time of target frame ``frame`` (1-based) at ``fps``, in ms: ``frame · 1000 / fps`` (a curve's
    x position; tables and captions print :func:`ms_at_frame`, this rounded)."""
    return frame * 1000 / fps


def ms_at_frame(frame: float, fps: float) -> int:
    """The milliseconds of target frame ``frame`` (1-based) at ``fps``: ``round(frame · 1000 / fps)``."""
    return round(frame_times_ms(frame, fps))


def frames_at_ms(ms: float, fps: float) -> int:
    """The target frame (1-based; a frame count) of a horizon of ``ms`` milliseconds at ``fps``:
    ``round(ms · fps / 1000)``."""
    return round(ms * fps / 1000)
