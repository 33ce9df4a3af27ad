"""``prepare cmu`` keeps walking_extra out of the store unless ``--include`` names it."""

from __future__ import annotations

import numpy as np
import pytest

from posecast.cli import main
from posecast.data.formats.cmu import CMU_ACTIONS
from posecast.data.prepare import prepare
from posecast.data.store import MotionStore
from posecast.errors import InputError


@pytest.fixture
def cmu_raw(tmp_path):
    """train/{walking, walking_extra} and test/walking: 120 Hz rows of 117 values."""
    rng = np.random.default_rng(3)
    for rel in ("train/walking/walking_1", "train/walking_extra/walking_7", "train/walking_extra/walking_8"):
        path = tmp_path / "raw" / f"{rel}.txt"
        path.parent.mkdir(parents=True, exist_ok=True)
        np.savetxt(path, rng.normal(0, 0.2, (200, 117)), delimiter=",", fmt="%.6f")
    (tmp_path / "raw" / "test" / "walking").mkdir(parents=True)
    (tmp_path / "raw" / "test" / "walking" / "walking_1.txt").write_text(
        (tmp_path / "raw" / "train" / "walking" / "walking_1.txt").read_text()
    )
    return tmp_path / "raw"


def _actions(store, split="train"):
    return sorted(r.action for r in MotionStore.open(store).sequences(split))


def test_walking_extra_is_left_out_of_the_benchmark_split(cmu_raw, tmp_path, capsys):
    assert "walking_extra" not in CMU_ACTIONS
    assert main(["prepare", "cmu", "--raw", str(cmu_raw), "--out", str(tmp_path / "s"), "--no-progress"]) == 0
    assert _actions(tmp_path / "s") == ["walking"]
    out = capsys.readouterr().out
    assert "walking_extra (2)" in out and "--include walking_extra keeps them" in out


def test_include_keeps_walking_extra(cmu_raw, tmp_path):
    argv = ["prepare", "cmu", "--raw", str(cmu_raw), "--out", str(tmp_path / "s"), "--no-progress"]
    assert main([*argv, "--include", "walking_extra"]) == 0
    assert _actions(tmp_path / "s") == ["walking", "walking_extra", "walking_extra"]
    report = prepare("cmu", raw=cmu_raw, out=tmp_path / "api", include=["walking_extra"], progress=False)
    assert report.sequences["train"] == 3 and not report.left_out


def test_include_is_a_cmu_option(small_h36m, tmp_path):
    with pytest.raises(InputError, match="include"):
        prepare("h36m", raw=small_h36m, out=tmp_path / "s", include=["walking_extra"], progress=False)
