"""The resume policy below the CLI: ``posecast.api.train(..., resume=True)`` continues a run bit for bit."""

from __future__ import annotations

import pytest
import torch

from posecast import api
from posecast.errors import InputError
from posecast.fileio import load_torch_file
from posecast.runs import RunFolder
from posecast.training.resume import MAY_CHANGE_ON_RESUME, changed_keys

TINY = [
    "model.rnn.hidden=16",
    "model.rnn.embed=8",
    "model.spl.hidden=4",
    "train.validate_every=2",
    "train.checkpoint_every=2",
    "train.device=cpu",
]


def _fresh_run(store, out, steps: int):
    return api.train(
        "synthetic/rnn-spl", [*TINY, f"train.max_steps={steps}"], data=store, out=out, evaluate=False, progress=False
    )


def test_api_resume_continues_and_gives_the_weights_of_one_run(synthetic_store, tmp_path):
    once, twice = tmp_path / "once", tmp_path / "twice"
    assert _fresh_run(synthetic_store, once, 4).step == 4
    assert _fresh_run(synthetic_store, twice, 2).step == 2
    torch.manual_seed(99)  # a fresh process's random state: the resume restores the run's own
    result = api.train(overrides=["train.max_steps=4"], out=twice, resume=True, evaluate=False, progress=False)
    assert result.step == 4
    a, b = load_torch_file(RunFolder(once).last), load_torch_file(RunFolder(twice).last)
    assert b["config"]["train"]["max_steps"] == 4
    for key, value in a["model"].items():
        torch.testing.assert_close(b["model"][key], value, rtol=0, atol=0)


def test_api_resume_refuses_another_experiment(synthetic_store, tmp_path):
    run = tmp_path / "run"
    _fresh_run(synthetic_store, run, 2)
    with pytest.raises(InputError, match=r"other values of model\.rnn\.hidden, train\.lr; a resume may change only"):
        api.train(overrides=["model.rnn.hidden=8", "train.lr=0.5"], out=run, resume=True, evaluate=False)
    with pytest.raises(InputError, match="other values of model.rnn.hidden"):  # the preset form too
        api.train("synthetic/rnn-spl", [*TINY[1:], "train.max_steps=2"], out=run, resume=True, evaluate=False)


def test_api_resume_of_a_folder_without_a_run(tmp_path):
    with pytest.raises(InputError, match=r"last\.pt: nothing to resume"):
        api.train(out=tmp_path / "empty", resume=True)


def test_api_train_needs_a_preset_for_a_fresh_run(tmp_path):
    with pytest.raises(InputError, match="train needs PRESET_OR_YAML"):
        api.train(out=tmp_path / "run")


def test_changed_keys_are_dotted_and_cover_missing_keys():
    old = {"train": {"lr": 1.0, "max_steps": 2}, "model": {"hidden": 8}}
    new = {"train": {"lr": 1.0, "max_steps": 4}, "model": {"hidden": 8, "extra": 1}, "name": "x"}
    assert changed_keys(old, new) == {"train.max_steps", "model.extra", "name"}
    assert changed_keys(old, old) == set()
    assert "train.max_steps" in MAY_CHANGE_ON_RESUME and "train.lr" not in MAY_CHANGE_ON_RESUME
