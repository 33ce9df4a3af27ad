"""What ``posecast train`` says as it goes, and what ``evaluate`` leaves in the run."""

from __future__ import annotations

import json

import pytest
import yaml

import posecast.training.experiment as experiment
from posecast.cli import main
from posecast.evaluation.tables import format_result
from posecast.training.validation import criterion_label

TINY = [
    "model.rnn.hidden=16",
    "model.rnn.embed=8",
    "model.spl.hidden=4",
    "train.max_steps=4",
    "train.validate_every=2",
    "train.checkpoint_every=2",
    "train.device=cpu",
]


@pytest.fixture
def trained(synthetic_store, tmp_path, capsys):
    """A 4-step run with progress lines (stderr is no terminal under capsys), and what it printed."""
    run = tmp_path / "run"
    assert main(["train", "synthetic/rnn-spl", *TINY, "--data", str(synthetic_store), "--out", str(run)]) == 0
    return run, capsys.readouterr()


def test_validation_lines_name_the_metric_and_unit_and_the_test_table_ends_training(trained):
    run, printed = trained
    frames = yaml.safe_load((run / "config.yaml").read_text())["eval"]["validation_frames"]
    assert f"validation joint angle sum over {frames} frames (rad): " in printed.err  # amass-spl's criterion
    result = json.loads((run / "eval" / "amass-spl.json").read_text())
    assert format_result(result) in printed.out  # the table `posecast score` prints


@pytest.mark.parametrize(
    "protocol, expected",
    [("amass-spl", "joint angle sum over 24 frames (rad)"), ("h36m-3d-256", "mpjpe mean over 25 frames (mm)")],
)
def test_criterion_label(protocol, expected):
    assert criterion_label(protocol, 24 if protocol == "amass-spl" else 25) == expected


def test_resume_says_its_step_and_a_finished_run_is_not_tested_again(trained, monkeypatch, capsys):
    run, _ = trained
    before = (run / "eval" / "amass-spl.json").read_text()

    def no_test(*args, **kwargs):
        raise AssertionError("the finished run was tested again")

    monkeypatch.setattr(experiment, "evaluate_forecaster", no_test)
    assert main(["train", "--resume", str(run)]) == 0
    printed = capsys.readouterr()
    assert f"{run} finished at step 4; nothing to train" in printed.out
    assert format_result(json.loads(before)) in printed.out  # read back from RUN/eval
    assert (run / "eval" / "amass-spl.json").read_text() == before
    monkeypatch.undo()
    assert main(["train", "--resume", str(run), "train.max_steps=6", "--no-eval"]) == 0
    assert f"resuming {run} at step 4 of 6" in capsys.readouterr().out


def test_evaluate_writes_the_runs_result_and_keeps_other_protocols(trained, synthetic_store, capsys):
    """`evaluate` writes the run's result, so `report` of a re-evaluated (or imported) run finds it; other protocols'
    results stay."""
    run, _ = trained
    trained_result = json.loads((run / "eval" / "amass-spl.json").read_text())
    (run / "eval" / "amass-spl.json").unlink()
    other = run / "eval" / "h36m-srnn.json"
    other.write_text("{}")
    assert main(["evaluate", str(run), "--protocol", "amass-spl", "--data", str(synthetic_store)]) == 0
    assert f"wrote {run / 'eval' / 'amass-spl.json'}" in capsys.readouterr().out
    again = json.loads((run / "eval" / "amass-spl.json").read_text())
    assert again["per_frame"] == trained_result["per_frame"]
    assert (again["preset"], again["seed"], again["run"]) == ("synthetic/rnn-spl", 1234, str(run))
    assert other.read_text() == "{}"
    other.unlink()
    assert main(["report", str(run)]) == 0
    assert "synthetic/rnn-spl" in capsys.readouterr().out
    # other target frames than the protocol's are not the protocol's result: no file
    (run / "eval" / "amass-spl.json").unlink()
    args = ["--protocol", "amass-spl", "--data", str(synthetic_store), "--target-frames", "30"]
    assert main(["evaluate", str(run / "checkpoints" / "best.pt"), *args]) == 0
    assert not (run / "eval" / "amass-spl.json").exists()
