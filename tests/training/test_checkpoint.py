import random

import numpy as np
import pytest
import torch

from posecast.errors import InputError
from posecast.fileio import WriteError, load_torch_file, save_torch_file
from posecast.training.checkpoint import capture_rng_state, restore_rng_state


def test_round_trip_loads_with_weights_only(tmp_path):
    obj = {"w": torch.arange(4.0), "step": 3, "rng": capture_rng_state(), "nested": {"a": [1, 2.5, "x", None]}}
    save_torch_file(tmp_path / "c.pt", obj)
    back = load_torch_file(tmp_path / "c.pt")
    torch.testing.assert_close(back["w"], obj["w"])
    assert back["nested"] == obj["nested"] and back["step"] == 3


def test_failing_write_leaves_the_old_file_intact(tmp_path, monkeypatch):
    path = tmp_path / "last.pt"
    save_torch_file(path, {"step": 1})

    def broken_save(obj, f, *args, **kwargs):
        f.write(b"half a checkpoint")
        raise OSError("disk full")

    monkeypatch.setattr(torch, "save", broken_save)
    with pytest.raises(OSError, match="disk full"):
        save_torch_file(path, {"step": 2})
    monkeypatch.undo()
    assert load_torch_file(path) == {"step": 1}
    assert [p.name for p in tmp_path.iterdir()] == ["last.pt"]  # no temporary file left behind


def test_failing_replace_leaves_the_old_file_intact(tmp_path, monkeypatch):
    path = tmp_path / "last.pt"
    save_torch_file(path, {"step": 1})
    monkeypatch.setattr("os.replace", lambda *a: (_ for _ in ()).throw(OSError("replace failed")))
    with pytest.raises(WriteError, match=f"{path}: cannot write"):
        save_torch_file(path, {"step": 2})
    monkeypatch.undo()
    assert load_torch_file(path) == {"step": 1}
    assert [p.name for p in tmp_path.iterdir()] == ["last.pt"]


def test_rng_states_continue_exactly(tmp_path):
    save_torch_file(tmp_path / "r.pt", {"rng": capture_rng_state()})
    first = (random.random(), np.random.rand(3).tolist(), torch.rand(3).tolist())
    restore_rng_state(load_torch_file(tmp_path / "r.pt")["rng"])
    assert (random.random(), np.random.rand(3).tolist(), torch.rand(3).tolist()) == first


def test_missing_checkpoint(tmp_path):
    with pytest.raises(InputError, match="nope.pt: no such checkpoint"):
        load_torch_file(tmp_path / "nope.pt")
