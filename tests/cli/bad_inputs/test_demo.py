"""``posecast demo``: bad output folders and bad numbers."""

from __future__ import annotations

import pytest

from .kit import folder_output_cases, numbers, s

CASES = [
    # no disk-full case: it would train the demo's models first (the other commands' cases cover the writes)
    *folder_output_cases("demo", lambda w, o: s("demo", "--out", o, "--steps", "1", "--no-progress"), disk_full=False),
    *numbers(
        [
            (
                "demo-steps-zero",
                lambda w, d: s("demo", "--out", d / "demo", "--steps", "0"),
                "--steps",
                "must be at least 1",
            ),
            (
                "demo-steps-text",
                lambda w, d: s("demo", "--out", d / "demo", "--steps", "many"),
                "--steps",
                "expected an integer",
            ),
            (
                "demo-seed-negative",
                lambda w, d: s("demo", "--out", d / "demo", "--seed=-1"),
                "--seed",
                "must not be negative",
            ),
        ]
    ),
]


@pytest.mark.parametrize("case", CASES, ids=lambda c: c.id)
def test_bad_input(case, check_bad_input):
    check_bad_input(case)
