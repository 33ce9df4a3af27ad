"""Positions as a representation: a tiny h36m3d/rnn-spl trains end to end, and rotation runs score in mm."""

from __future__ import annotations

import json
import warnings

import pytest
import torch

from posecast.cli import main
from posecast.data.features import features_to_positions, to_features
from posecast.evaluation.protocols import get_protocol, list_protocols
from posecast.forecaster import Forecaster
from posecast.rotations import expmap_to_rotmat
from posecast.skeleton import get_skeleton

TINY = [
    "model.rnn.hidden=16",
    "model.rnn.embed=8",
    "model.seq2seq.hidden=16",
    "model.spl.hidden=4",
    "model.dense.hidden=8",
    "train.max_steps=6",
    "train.validate_every=3",
    "train.checkpoint_every=3",
    "train.log_every=3",
    "train.device=cpu",
    "data.batch_size=4",
]


def _train(preset: str, store, out, *extra: str) -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the small store holds 2 of 15 actions
        assert main(["train", preset, "--data", str(store), "--out", str(out), "--no-progress", *TINY, *extra]) == 0


def test_xyz_features_are_the_position_joints_in_metres():
    skel = get_skeleton("h36m")
    expmap = torch.zeros(2, 3, 32, 3, dtype=torch.float64)
    expmap[..., list(skel.major_joints), :] = (
        torch.randn(2, 3, 21, 3, dtype=torch.float64) * 0.3
    )  # the others are 0 in H3.6M
    features = to_features(expmap, skel, "xyz")  # (B, T, 66)
    assert features.shape == (2, 3, 66)
    mm = skel.positions_mm(expmap_to_rotmat(expmap))
    torch.testing.assert_close(features.unflatten(-1, (22, 3)) * 1000, mm[..., list(skel.position_joints), :])
    torch.testing.assert_close(features_to_positions(features, skel, "xyz"), mm[..., list(skel.position_joints), :])
    # a rotation model's features become the same positions by FK
    rotations = to_features(expmap, skel, "rotmat")
    torch.testing.assert_close(features_to_positions(rotations, skel, "rotmat"), mm[..., list(skel.position_joints), :])


@pytest.mark.parametrize("preset", ["h36m3d/rnn-spl", "h36m3d/rnn", "h36m3d/seq2seq"])
def test_a_positions_model_trains_and_scores_in_mm(preset, small_h36m_store, tmp_path):
    run = tmp_path / "run"
    _train(preset, small_h36m_store, run)
    result = json.loads((run / "eval" / "h36m-3d-256.json").read_text())
    assert result["unit"] == "mm" and set(result["actions"]) == {"walking", "eating"}
    assert all(v > 0 for v in result["average"]["mpjpe"])
    forecaster = Forecaster.load(run)
    assert forecaster.rep == "xyz" and forecaster.model.feature_size == 66
    log = [json.loads(line) for line in (run / "log.jsonl").read_text().splitlines()]
    assert any("validation" in str(entry) for entry in log)  # validated on S11 (mpjpe_mean)


def _scores_h36m_positions(protocol) -> bool:
    return protocol.skeleton == "h36m" and protocol.metric == "mpjpe"


def test_a_rotation_run_scores_on_the_3d_protocols(small_h36m_store, tmp_path, capsys):
    run = tmp_path / "rot"
    _train("h36m/rnn-spl", small_h36m_store, run)
    positions = [name for name in list_protocols() if _scores_h36m_positions(get_protocol(name))]
    assert len(positions) >= 2, positions  # h36m-3d-256 and h36m-3d-8 at least
    for protocol in positions:
        out = tmp_path / f"{protocol}.json"
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            assert (
                main(
                    ["evaluate", str(run), "--protocol", protocol, "--data", str(small_h36m_store), "--json", str(out)]
                )
                == 0
            )
        assert json.loads(out.read_text())["average"]["mpjpe"][0] > 0
    capsys.readouterr()
    xyz = tmp_path / "xyz"
    _train("h36m3d/rnn", small_h36m_store, xyz)
    assert main(["evaluate", str(xyz), "--protocol", "h36m-srnn", "--data", str(small_h36m_store)]) == 2
    assert "positions (xyz) model" in capsys.readouterr().err


def test_a_cmu_model_trains_on_both_cmu_protocols(small_cmu_store, tmp_path):
    for preset, protocol in (("cmu/rnn-spl", "cmu-euler-8"), ("cmu3d/rnn-spl", "cmu-3d-8")):
        run = tmp_path / preset.replace("/", "-")
        _train(preset, small_cmu_store, run)
        assert json.loads((run / "eval" / f"{protocol}.json").read_text())["protocol"] == protocol
