"""Milliseconds and frames: one pair of conversions with one rounding rule, and no module computes its own."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from posecast.data.frames import frame_times_ms, frames_at_ms, ms_at_frame
from posecast.evaluation.protocols import PROTOCOLS

SRC = Path(__file__).resolve().parents[2] / "src" / "posecast"


@pytest.mark.parametrize(
    ("frame", "fps", "ms"),
    [(1, 25.0, 40), (1, 60.0, 17), (3, 30.0, 100), (24, 60.0, 400), (25, 25.0, 1000), (2, 30.0, 67)],
)
def test_ms_at_frame_by_hand(frame, fps, ms):
    assert ms_at_frame(frame, fps) == ms and frame_times_ms(frame, fps) == pytest.approx(frame * 1000 / fps)


@pytest.mark.parametrize(
    ("ms", "fps", "frame"),
    # halves go to the even frame: 100 ms at 25 fps is 2.5 frames → 2, 300 ms is 7.5 → 8 (Python's round)
    [(400, 60.0, 24), (1000, 25.0, 25), (80, 25.0, 2), (100, 25.0, 2), (300, 25.0, 8), (560, 30.0, 17)],
)
def test_frames_at_ms_by_hand(ms, fps, frame):
    assert frames_at_ms(ms, fps) == frame


@pytest.mark.parametrize("fps", [25.0, 30.0, 50.0, 60.0, 120.0])
def test_a_frames_milliseconds_lead_back_to_the_frame(fps):
    assert all(frames_at_ms(ms_at_frame(frame, fps), fps) == frame for frame in range(1, 301))


@pytest.mark.parametrize("name", list(PROTOCOLS))
def test_each_protocols_labels_are_its_frames_times_or_the_published_ones(name):
    proto = PROTOCOLS[name]
    computed = tuple(ms_at_frame(f + 1, proto.fps) for f in proto.report_frames)  # report_frames are 0-based
    assert proto.report_ms == (proto.report_labels_ms or computed)


def test_no_module_converts_milliseconds_and_frames_itself():
    convert = re.compile(r"1000(\.0)?\s*/\s*[\w.()]*fps|fps[\w.()]*\s*/\s*1000(\.0)?\b")
    found = [
        f"{path.relative_to(SRC)}:{n}"
        for path in sorted(SRC.rglob("*.py"))
        if path.name != "frames.py"
        for n, line in enumerate(path.read_text().splitlines(), 1)
        if convert.search(line)
    ]
    assert found == []
