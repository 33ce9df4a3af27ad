"""``posecast train``, ``evaluate`` and ``list`` through the command-line entry point."""

from __future__ import annotations

import json

import pytest

from posecast.cli import main
from posecast.fileio import load_torch_file

TINY = [
    "model.rnn.hidden=16",
    "model.rnn.embed=8",
    "model.spl.hidden=4",
    "train.max_steps=6",
    "train.validate_every=3",
    "train.checkpoint_every=3",
    "train.device=cpu",
]


def test_train_then_evaluate(synthetic_store, tmp_path, capsys):
    run = tmp_path / "run"
    assert (
        main(["train", "synthetic/rnn-spl", *TINY, "--data", str(synthetic_store), "--out", str(run), "--no-progress"])
        == 0
    )
    assert "6 steps" in capsys.readouterr().out
    assert {"config.yaml", "log.jsonl", "checkpoints", "eval"} <= {p.name for p in run.iterdir()}
    trained = json.loads((run / "eval" / "amass-spl.json").read_text())
    assert trained["protocol"] == "amass-spl" and trained["preset"] == "synthetic/rnn-spl" and trained["seed"] == 1234

    out = tmp_path / "eval.json"
    assert (
        main(
            [
                "evaluate",
                str(run / "checkpoints" / "best.pt"),
                "--protocol",
                "amass-spl",
                "--data",
                str(synthetic_store),
                "--json",
                str(out),
            ]
        )
        == 0
    )
    printed = capsys.readouterr().out
    again = json.loads(out.read_text())
    assert again["until"] == trained["until"] and again["per_frame"] == trained["per_frame"]
    assert "amass-spl" in printed


def test_resume_continues_with_overrides(synthetic_store, tmp_path, capsys):
    run = tmp_path / "run"
    args = ["--data", str(synthetic_store), "--out", str(run), "--no-progress", "--no-eval"]
    assert main(["train", "synthetic/rnn", *TINY, *args]) == 0
    assert main(["train", "synthetic/rnn", *TINY, *args]) == 2  # the run exists: refuse to overwrite it
    assert "--resume" in capsys.readouterr().err
    assert main(["train", "--resume", str(run), "train.max_steps=9", "--no-progress", "--no-eval"]) == 0
    last = load_torch_file(run / "checkpoints" / "last.pt")
    assert last["train"]["step"] == 9 and last["config"]["train"]["max_steps"] == 9
    # the preset form: the same preset and overrides, a longer run
    longer = [item if not item.startswith("train.max_steps") else "train.max_steps=11" for item in TINY]
    assert main(["train", "synthetic/rnn", *longer, *args, "--resume"]) == 0
    assert load_torch_file(run / "checkpoints" / "last.pt")["train"]["step"] == 11
    capsys.readouterr()
    assert main(["train", "synthetic/rnn", *longer, "train.lr=0.5", *args, "--resume"]) == 2
    assert "train.lr" in capsys.readouterr().err


def test_bad_override_is_a_clean_error(synthetic_store, tmp_path, capsys):
    code = main(
        ["train", "synthetic/rnn-spl", "train.lrr=1", "--data", str(synthetic_store), "--out", str(tmp_path / "r")]
    )
    assert code == 2
    assert "unknown key 'train.lrr'" in capsys.readouterr().err
    assert main(["train", "--resume", str(tmp_path / "nothing")]) == 2


@pytest.mark.parametrize(
    "what, expect", [("presets", ["h36m/rnn-spl"]), ("models --parameters", ["6,299,399", "6,295,303"])]
)
def test_list(what, expect, capsys):
    assert main(["list", *what.split()]) == 0
    out = capsys.readouterr().out
    assert all(e in out for e in expect)  # models: torch's count and the SPL authors' (one RNN bias)


@pytest.mark.slow
@pytest.mark.data
def test_h36m_validation_equals_the_srnn_protocol(h36m_dir, tmp_path):
    """The early-stopping score on H3.6M is the mean of ``posecast evaluate``'s SRNN Euler errors."""
    import numpy as np
    import torch

    from posecast.data.store import MotionStore
    from posecast.evaluation.runner import baseline_forecaster, evaluate_samples
    from posecast.evaluation.samples import protocol_samples
    from posecast.skeleton import get_skeleton
    from posecast.training.validation import make_validator

    assert main(["prepare", "h36m", "--raw", str(h36m_dir), "--out", str(tmp_path / "store"), "--no-progress"]) == 0
    store = MotionStore.open(tmp_path / "store")
    zero_velocity = baseline_forecaster("zero-velocity", skeleton=get_skeleton("h36m"), protocol="h36m-srnn")

    score = make_validator(store, protocol="h36m-srnn")(zero_velocity)
    result = evaluate_samples(zero_velocity, protocol_samples(store, "h36m-srnn"))
    expected = np.mean([np.mean(v) for v in result["srnn_euler"].values()])
    torch.testing.assert_close(torch.tensor(score, dtype=torch.float64), torch.tensor(expected, dtype=torch.float64))


def test_a_store_of_another_dataset_is_refused_before_training(synthetic_store, tmp_path, capsys):
    code = main(
        ["train", "h36m/rnn-spl", "--data", str(synthetic_store), "--out", str(tmp_path / "r"), "--no-progress"]
    )
    assert code == 2
    assert "'synthetic' store" in capsys.readouterr().err
