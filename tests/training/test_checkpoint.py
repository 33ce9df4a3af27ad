import random

import numpy as np
import pytest
import torch

from posecast.training import checkpoint
from posecast.training.checkpoint import capture_rng_state, load_checkpoint, restore_rng_state, save_atomic


def test_round_trip_loads_with_weights_only(tmp_path):
    obj = {"w": torch.arange(4.0), "step": 3, "rng": capture_rng_state(), "nested": {"a": [1, 2.5, "x", None]}}
    save_atomic(obj, tmp_path / "c.pt")
    back = load_checkpoint(tmp_path / "c.pt")
    torch.testing.assert_close(back["w"], obj["w"])
    assert back["nested"] == obj["nested"] and back["step"] == 3


def test_failing_write_leaves_the_old_file_intact(tmp_path, monkeypatch):
    path = tmp_path / "last.pt"
    save_atomic({"step": 1}, path)

    def broken_save(obj, f, *args, **kwargs):
        f.write(b"half a checkpoint")
        raise OSError("disk full")

    monkeypatch.setattr(checkpoint.torch, "save", broken_save)
    with pytest.raises(OSError, match="disk full"):
        save_atomic({"step": 2}, path)
    monkeypatch.undo()
    assert load_checkpoint(path) == {"step": 1}
    assert [p.name for p in tmp_path.iterdir()] == ["last.pt"]  # no temporary file left behind


def test_failing_replace_leaves_the_old_file_intact(tmp_path, monkeypatch):
    path = tmp_path / "last.pt"
    save_atomic({"step": 1}, path)
    monkeypatch.setattr("os.replace", lambda *a: (_ for _ in ()).throw(OSError("replace failed")))
    with pytest.raises(OSError):
        save_atomic({"step": 2}, path)
    monkeypatch.undo()
    assert load_checkpoint(path) == {"step": 1}
    assert [p.name for p in tmp_path.iterdir()] == ["last.pt"]


def test_rng_states_continue_exactly(tmp_path):
    save_atomic({"rng": capture_rng_state()}, tmp_path / "r.pt")
    first = (random.random(), np.random.rand(3).tolist(), torch.rand(3).tolist())
    restore_rng_state(load_checkpoint(tmp_path / "r.pt")["rng"])
    assert (random.random(), np.random.rand(3).tolist(), torch.rand(3).tolist()) == first


def test_missing_checkpoint(tmp_path):
    with pytest.raises(FileNotFoundError, match="no such checkpoint"):
        load_checkpoint(tmp_path / "nope.pt")
