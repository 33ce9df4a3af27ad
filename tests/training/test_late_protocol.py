"""A protocol registered after ``posecast.training.config`` is imported trains, evaluates and views:
the config asks the protocol registry when it is checked, not a list taken at import."""

from __future__ import annotations

import dataclasses
import json

import pytest

import posecast.training.config  # noqa: F401  (imported before the protocol exists)
from posecast.cli import main
from posecast.config import load_config
from posecast.errors import InputError
from posecast.evaluation.protocols import PROTOCOLS
from posecast.evaluation.resolve import register_protocol

LATE = "amass-spl-late"


@pytest.fixture
def late_protocol():
    register_protocol(dataclasses.replace(PROTOCOLS["amass-spl"], name=LATE))
    try:
        yield LATE
    finally:
        del PROTOCOLS[LATE]


def test_a_protocol_registered_after_import_is_accepted(late_protocol):
    assert load_config("synthetic/rnn-spl", [f"eval.protocol={late_protocol}"]).eval.protocol == late_protocol


def test_a_protocol_registered_after_import_trains_evaluates_and_views(late_protocol, synthetic_store, tmp_path):
    run, store = tmp_path / "run", str(synthetic_store)
    tiny = [
        "model.rnn.hidden=8",
        "model.spl.hidden=2",
        "train.max_steps=2",
        "train.validate_every=2",
        "train.device=cpu",
    ]
    argv = ["train", "synthetic/rnn-spl", f"eval.protocol={late_protocol}", *tiny, "--data", store, "--out", str(run)]
    assert main([*argv, "--no-progress"]) == 0
    trained = json.loads((run / "eval" / f"{late_protocol}.json").read_text())
    assert trained["protocol"] == late_protocol
    scores = tmp_path / "eval.json"
    best = str(run / "checkpoints" / "best.pt")
    assert main(["evaluate", best, "--protocol", late_protocol, "--data", store, "--json", str(scores)]) == 0
    assert json.loads(scores.read_text())["per_frame"] == trained["per_frame"]
    page = tmp_path / "view.html"
    assert (
        main(["view", str(run), "--data", store, "--protocol", late_protocol, "--windows", "1", "--out", str(page)])
        == 0
    )
    assert page.stat().st_size > 0


def test_an_unknown_protocol_names_the_registered_ones():
    with pytest.raises(InputError, match=r"eval.protocol='missing'; expected one of \['amass-spl'"):
        load_config("synthetic/rnn-spl", ["eval.protocol=missing"])
