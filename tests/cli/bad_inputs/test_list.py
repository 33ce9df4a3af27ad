"""``posecast list`` and the top level: what is not a command or not a list."""

from __future__ import annotations

import pytest

from .kit import usage

CASES = [
    *usage(None, {"unknown-command": (["frobnicate"], "frobnicate", "invalid choice")}),
    *usage("list", {"what": (["list", "everything"], "everything", "invalid choice")}),
]


@pytest.mark.parametrize("case", CASES, ids=lambda c: c.id)
def test_bad_input(case, check_bad_input):
    check_bad_input(case)
