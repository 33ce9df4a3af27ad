"""Deterministic hash splits and the SPL split-list matching rule."""

from __future__ import annotations

from collections import Counter

import pytest

from posecast.data.splits import SplitLists, carve_validation, hash_fraction, hash_split, split_key
from posecast.errors import InputError


def test_hash_split_is_deterministic_and_stable():
    paths = [f"ACCAD/Subject{i % 7}/motion_{i}_poses.npz" for i in range(2000)]
    first = {p: hash_split(p) for p in paths}
    assert first == {p: hash_split(p) for p in reversed(paths)}  # order and set size do not matter
    assert hash_split("a/b.txt") == hash_split("a/b.npz")  # extension ignored: copies agree
    counts = Counter(first.values())
    assert 0.87 < counts["train"] / 2000 < 0.93 and 0.03 < counts["test"] / 2000 < 0.07
    assert hash_split(paths[0], seed=1) in ("train", "validation", "test")
    assert [hash_fraction(p, seed=1) for p in paths[:50]] != [hash_fraction(p) for p in paths[:50]]


def test_carve_validation_share():
    counts = Counter(carve_validation(f"train/c/c_{i}.npz") for i in range(4000))
    assert 0.035 < counts["validation"] / 4000 < 0.07  # 5 / 95 of the train folder


def test_split_key_dip_names():
    dip = split_key("ACCAD/Female1General_c3dA10_SB__SB2__SB_lie_SB_to_SB_crouch_dynamics.pkl")
    amass = split_key("ACCAD/Female1General_c3d/A10 - lie to crouch_poses.npz")
    assert dip == amass == ("ACCAD", "Female1General_c3dA10_SB__SB2__SB_lie_SB_to_SB_crouch")
    assert split_key("HDM05/bd/HDM_bd_01-01_02_120_poses.npz") == split_key(
        "HDM05/bdHDM_bd_01_SB2_01_02_120_dynamics.pkl"
    )


def test_split_lists(tmp_path):
    (tmp_path / "training_fnames.txt").write_text(
        "ACCAD/Male1Walking_c3dWalk_SB_B10_dynamics.pkl\nCMU/01_01_01.pkl\nSSM/x.pkl\n"
    )
    (tmp_path / "validation_fnames.txt").write_text("CMU/01_01_02.pkl\nSSM/x_dynamics.pkl\n")
    (tmp_path / "test_fnames.txt").write_text("CMU/02_02_05.pkl\n")
    lists = SplitLists.from_dir(tmp_path)
    assert lists.lookup("ACCAD/Male1Walking_c3d/Walk B10_poses.npz") == "train"
    assert lists.lookup("CMU/01/01_02_poses.npz") == "validation"
    assert lists.lookup("02/02_05_poses.npz", raw_name="CMU") == "test"  # --raw AMASS/CMU
    assert lists.lookup("SSM/x.npz") == "validation"  # x.pkl and x_dynamics.pkl disagree: evaluation split wins
    assert lists.lookup("accad/male1walking_c3d/walk-b10.npz") == "train"  # loose key
    assert lists.lookup("CMU/03/03_01_poses.npz") is None
    empty = tmp_path / "empty"
    empty.mkdir()
    with pytest.raises(InputError, match="no split lists"):
        SplitLists.from_dir(empty)
    with pytest.raises(InputError, match="split folder not found"):
        SplitLists.from_dir(tmp_path / "missing")


@pytest.mark.data
def test_real_spl_lists(datasets_dir):
    folder = datasets_dir / "spl_amass_splits"
    if not folder.is_dir():
        pytest.skip(f"{folder} not found")
    lists = SplitLists.from_dir(folder)
    assert Counter(lists.exact.values())["test"] == 385 and Counter(lists.exact.values())["validation"] == 343
    assert lists.lookup("ACCAD/Female1General_c3d/A10 - lie to crouch_poses.npz") == "train"
    assert lists.lookup("CMU/01/01_06_poses.npz") == "test"
