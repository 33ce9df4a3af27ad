"""``posecast report``: bad outputs, damaged and foreign result files, runs without results."""

from __future__ import annotations

import json

import pytest

from .kit import Case, folder, folder_output_cases, s, usage, write


def _damaged_result(change):
    """A copy of the good result JSON that ``change(result)`` spoils."""

    def setup(w, d):
        result = json.loads(w.result.read_text())
        change(result)
        write(d / "r.json", json.dumps(result))

    return setup


#: kind → (change, what the line names, the problem)
DAMAGED = {
    "until-string": (
        lambda r: r["until"][next(iter(r["until"]))].update(joint_angle="x"),
        "until.",
        "must map metrics to numbers",
    ),
    "pck-string": (lambda r: r["per_frame"].update(pck="x"), "per_frame.pck", "must be lists of numbers"),
    "series-strings": (
        lambda r: r["per_frame"].update(joint_angle=["a", "b"]),
        "per_frame.joint_angle",
        "must be lists of numbers",
    ),
    "n-samples-string": (lambda r: r.update(n_samples="many"), "'n_samples'", "must be a number"),
    "until-keys": (lambda r: r.update(until={"x": {}}), "result", "no value until"),
}

#: file text → (what the line names, the problem)
FOREIGN = {
    "binary": (b"\xff" + bytes(range(128, 191)) + b"\xff", "r.json", "invalid JSON"),
    "list": ("[1, 2]", "r.json", "not a posecast result"),
    "number": ("3", "r.json", "a JSON int, not an object"),
    "not-json": ("{nope", "r.json", "invalid JSON"),
    "wrong-types": ('{"protocol": 1, "per_frame": {}, "until": {}}', "'protocol'", "not a posecast result"),
    "missing-keys": ('{"protocol": "amass-spl"}', "r.json", "no 'per_frame'"),
}


def _run_with_config(text: str):
    """A run folder of the good result whose ``config.yaml`` holds ``text``."""

    def setup(w, d):
        write(d / "run" / "eval" / "amass-spl.json", w.result.read_text())
        write(d / "run" / "config.yaml", text)

    return setup


#: run config text → (what the line names, the problem)
CONFIGS = {
    "config-not-yaml": ("a: [1, 2\n", "config.yaml", "not a readable run config"),
    "config-list": ("- 1\n- 2\n", "config.yaml", "not a run config"),
    "config-binary": (b"\xff\xfe\x00a", "config.yaml", "not a readable run config"),
}


def _old_report(w, d):
    """An --out folder that holds an earlier report (and a file of the user's): both must survive a failure."""
    write(d / "out" / "report.md", "# the earlier report\n")
    write(d / "out" / "notes.txt", "mine\n")


CASES = [
    *folder_output_cases("report", lambda w, o: s("report", w.result, "--out", o)),
    # the disk fills after two files of the report were written whole: no partial report, none replaced
    Case(
        "report-disk-full-midway",
        lambda w, d: s("report", w.result, "--out", d / "out"),
        "out/report-long.csv",
        "No space left on device",
        disk_full=3,
    ),
    Case(
        "report-disk-full-midway-over-an-earlier-report",
        lambda w, d: s("report", w.result, "--out", d / "out"),
        "out/report-long.csv",
        "No space left on device",
        setup=_old_report,
        disk_full=3,
    ),
    Case(
        "report-out-name-too-long",
        lambda w, d: s("report", w.result, "--out", d / ("x" * 300)),
        "--out folder",
        "File name too long",
    ),
    *(
        Case(
            f"report-result-{kind}",
            lambda w, d: s("report", d / "r.json", w.result, "--out", d / "rep"),
            where,
            reason,
            setup=_damaged_result(change),
        )
        for kind, (change, where, reason) in DAMAGED.items()
    ),
    *(
        Case(
            f"report-{kind}",
            lambda w, d: s("report", d / "r.json", "--out", d / "rep"),
            where,
            reason,
            setup=lambda w, d, t=text: write(d / "r.json", t),
        )
        for kind, (text, where, reason) in FOREIGN.items()
    ),
    *(
        Case(f"report-{kind}", lambda w, d: s("report", d / "run"), where, reason, setup=_run_with_config(text))
        for kind, (text, where, reason) in CONFIGS.items()
    ),
    Case(
        "report-label-no-name", lambda w, d: s("report", w.result, "--label", w.result), "--label", "expected RUN=NAME"
    ),
    Case("report-label-other-run", lambda w, d: s("report", w.result, "--label", "x=y"), "--label", "not one of"),
    Case(
        "report-label-one-name-two-configs",
        lambda w, d: s("report", d / "a", d / "b", "--label", f"{d / 'a'}=same", "--label", f"{d / 'b'}=same"),
        "--label",
        "configs differ",
        setup=lambda w, d: [
            (write(d / r / "eval" / "amass-spl.json", w.result.read_text()), write(d / r / "config.yaml", text))
            for r, text in (("a", "train: {lr: 0.1}\n"), ("b", "train: {lr: 0.2}\n"))
        ],
    ),
    Case("report-run-without-results", lambda w, d: s("report", folder(d / "run")), "run", "no evaluation result"),
    Case("report-missing", lambda w, d: s("report", d / "nothing.json"), "nothing.json", "no such run folder"),
    *usage("report", {"empty": (["report", ""], "runs", "is empty")}),
]


@pytest.mark.parametrize("case", CASES, ids=lambda c: c.id)
def test_bad_input(case, check_bad_input):
    check_bad_input(case)
