"""Fixtures of the training tests: a small synthetic store and a tiny, fast experiment config."""

from __future__ import annotations

import pytest

from posecast.config import load_config
from posecast.data.synthetic import write_synthetic_store


@pytest.fixture(scope="session")
def synthetic_store(tmp_path_factory):
    """12 SMPL sequences of 200 frames at 60 fps: 10 train, 1 validation, 1 test (one 180-frame test window)."""
    path = tmp_path_factory.mktemp("data") / "synthetic"
    write_synthetic_store(path, num_sequences=12, seed=0, length=200)
    return path


@pytest.fixture
def tiny_config(synthetic_store):
    """``make(*overrides)``: synthetic/rnn-spl shrunk to a few seconds of CPU, on the synthetic store."""

    def make(*overrides: str):
        base = [
            f"data.store={synthetic_store}",
            "model.rnn.hidden=16",
            "model.rnn.embed=8",
            "model.seq2seq.hidden=16",
            "model.quaternet.hidden=16",
            "model.spl.hidden=4",
            "train.max_steps=8",
            "train.validate_every=4",
            "train.checkpoint_every=4",
            "train.log_every=2",
            "train.device=cpu",
        ]
        return load_config("synthetic/rnn-spl", [*base, *overrides])

    return make
