"""``posecast score``: bad outputs, damaged prediction files, bad arguments."""

from __future__ import annotations

import numpy as np
import pytest

from .kit import (
    Case,
    bad_predictions,
    copy_of,
    existing,
    file_output_cases,
    output_is_input_case,
    prediction_cases,
    rotmats,
    s,
    usage,
)


def _score(w, d, predictions):
    return s("score", "--protocol", "amass-spl", "--pred", predictions, "--json", existing(d, "out.json"))


CASES = [
    *file_output_cases(
        "score", lambda w, o: s("score", "--protocol", "amass-spl", "--pred", w.preds, "--json", o), ".json"
    ),
    output_is_input_case(
        "score",
        lambda w, d: s("score", "--protocol", "amass-spl", "--pred", d / "p.npz", "--json", d / "p.npz"),
        copy_of("preds", "p.npz"),
        "p.npz",
    ),
    *prediction_cases("score", _score, unreadable="not a readable .npz file"),
    Case(
        "score-predictions-no-target",
        lambda w, d: _score(w, d, d / "bad.npz"),
        "bad.npz",
        "missing array(s) target",
        setup=bad_predictions("no-target"),
    ),
    Case(
        "score-target-not-rotations",
        lambda w, d: _score(w, d, d / "bad.npz"),
        "target",
        "not made of rotation",
        setup=bad_predictions("not-rotations"),
    ),
    Case(
        "score-actions-numbers",
        lambda w, d: _score(w, d, d / "bad.npz"),
        "'actions'",
        "expected action names",
        setup=lambda w, d: np.savez(
            d / "bad.npz", pred=rotmats(2, 6), target=rotmats(2, 6), actions=np.array([1.5, 2.5])
        ),
    ),
    Case(
        "score-fingerprint-of-other-targets",
        lambda w, d: _score(w, d, d / "bad.npz"),
        "fingerprint",
        "are not the windows",
        setup=lambda w, d: np.savez(
            d / "bad.npz", pred=rotmats(2, 6), target=rotmats(2, 6), fingerprint=np.array("amass-spl:2:" + "0" * 64)
        ),
    ),
    Case(
        "score-fingerprint-of-another-protocol",
        lambda w, d: _score(w, d, d / "bad.npz"),
        "fingerprint",
        "exported for protocol h36m-srnn",
        setup=lambda w, d: np.savez(
            d / "bad.npz", pred=rotmats(2, 6), target=rotmats(2, 6), fingerprint=np.array("h36m-srnn:2:" + "0" * 64)
        ),
    ),
    Case(
        "score-fingerprint-numbers",
        lambda w, d: _score(w, d, d / "bad.npz"),
        "'fingerprint'",
        "expected the fingerprint",
        setup=lambda w, d: np.savez(d / "bad.npz", pred=rotmats(2, 6), target=rotmats(2, 6), fingerprint=np.ones(3)),
    ),
    Case(
        "score-data-other-windows",
        lambda w, d: [*_score(w, d, w.preds), "--data", str(w.store)],
        "target",
        "is not the amass-spl windows",
    ),
    *usage(
        "score",
        {
            "no-pred": (["score", "--protocol", "amass-spl"], "--pred", "arguments are required"),
            "protocol": (["score", "--protocol", "nope", "--pred", "PREDS"], "nope", "unknown protocol"),
            "rep": (
                ["score", "--protocol", "amass-spl", "--pred", "PREDS", "--rep", "euler"],
                "euler",
                "unknown representation",
            ),
            "skeleton": (
                ["score", "--protocol", "amass-spl", "--pred", "PREDS", "--skeleton", "robot"],
                "robot",
                "unknown skeleton",
            ),
            "missing-file": (["score", "--protocol", "amass-spl", "--pred", "MISSING"], "missing.npz", "no such file"),
            "json-empty": (["score", "--protocol", "amass-spl", "--pred", "PREDS", "--json="], "--json", "is empty"),
        },
    ),
]


@pytest.mark.parametrize("case", CASES, ids=lambda c: c.id)
def test_bad_input(case, check_bad_input):
    check_bad_input(case)
