"""The tables together: every command has one, every case names its problem, a few run as real processes."""

from __future__ import annotations

import importlib
import subprocess
import sys

import pytest

from posecast.cli import COMMAND_MODULES, command_name

from .conftest import assert_one_error_line, prepared, snapshot

#: commands with bad-input tables of their own (tests/viz/test_view.py, tests/models/test_simlpe.py)
OWN_SUITES = {"view", "import"}
#: the table before it was split per command had 398 cases; none may be lost
CASES_BEFORE_THE_SPLIT = 398


def _tables() -> dict[str, list]:
    commands = [command_name(m) for m in COMMAND_MODULES if command_name(m) not in OWN_SUITES]
    return {c: importlib.import_module(f".test_{c}", __package__).CASES for c in commands}


TABLES = _tables()
ALL = [case for cases in TABLES.values() for case in cases]


def test_every_command_has_a_table_of_its_own_cases():
    for command, cases in TABLES.items():
        assert cases, command
        for case in cases:
            # a case of `score` is named score-… or usage-score-… (the top level's own in the list table)
            named = case.id.removeprefix("usage-").split("-")[0]
            assert named == command or (command == "list" and case.id == "usage-unknown-command"), case.id
    ids = [case.id for case in ALL]
    assert len(ids) == len(set(ids)), sorted(i for i in ids if ids.count(i) > 1)
    assert len(ALL) >= CASES_BEFORE_THE_SPLIT


def test_every_case_names_the_problem_not_only_the_file():
    """``reason`` is a phrase of the problem (a few words; "NaN" says it alone), not a file, key or option name."""
    for case in ALL:
        assert case.where.strip(), case.id
        assert len(case.reason.split()) >= 2 or case.reason == "NaN", f"{case.id}: {case.reason!r}"
        assert case.reason.lower() != case.where.lower(), f"{case.id}: the reason only repeats {case.where!r}"


SUBPROCESS = (
    "evaluate-checkpoint-truncated",
    "render-bvh-deep",
    "score-out-read-only",
    "train-store-nan-poses",
    "report-binary",
)


@pytest.mark.parametrize("case", [c for c in ALL if c.id in SUBPROCESS], ids=lambda c: c.id)
def test_bad_input_in_a_real_process(case, w, tmp_path):
    """The ``posecast`` entry point itself: exit status 2 and one line, as a shell sees them."""
    d, argv, before = prepared(case, w, tmp_path)
    proc = subprocess.run(
        [sys.executable, "-m", "posecast", *argv], check=False, capture_output=True, text=True, timeout=300
    )
    assert_one_error_line(case, proc.returncode, proc.stderr)
    assert snapshot(d, w.root) == before
