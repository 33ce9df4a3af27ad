"""Golden numbers on real H3.6M data: Martinez's zero-velocity baseline as published
(docs/protocols/rotation.md#golden-numbers)."""

import json

import numpy as np
import pytest

from posecast.cli import main
from posecast.data.windows import srnn_windows
from posecast.evaluation.runner import baseline_forecaster, evaluate_samples
from posecast.evaluation.samples import protocol_samples

pytestmark = pytest.mark.data

# Martinez et al. 2017, zero-velocity rows at 80, 160, 320, 400 ms.
MARTINEZ_ZERO_VELOCITY = {
    "walking": [0.39, 0.68, 0.99, 1.15],
    "eating": [0.27, 0.48, 0.73, 0.86],
    "smoking": [0.26, 0.48, 0.97, 0.95],
}


@pytest.fixture(scope="module")
def srnn_result(h36m_dir):
    with pytest.warns(UserWarning, match="skipping"):  # the copy lacks some S5 files
        samples = protocol_samples(h36m_dir, "h36m-srnn")
    return evaluate_samples(
        baseline_forecaster("zero-velocity", skeleton=samples.scoring_skeleton(), protocol="h36m-srnn"), samples
    )


@pytest.mark.parametrize("action", sorted(MARTINEZ_ZERO_VELOCITY))
def test_zero_velocity_matches_martinez(srnn_result, action):
    values = np.asarray(srnn_result["srnn_euler"][action])[[1, 3, 7, 9]]
    np.testing.assert_array_equal(np.round(values, 2), MARTINEZ_ZERO_VELOCITY[action])


def test_incomplete_actions_are_skipped_not_reported(srnn_result):
    # S5 discussion_1/2, directions_1, sittingdown_1 and waiting_1/2 are absent from the copy
    assert {"discussion", "directions", "sittingdown", "waiting"} <= set(srnn_result["skipped_actions"])
    assert not {"discussion", "directions", "sittingdown", "waiting"} & set(srnn_result["srnn_euler"])
    assert srnn_result["n_samples"] == 8 * len(srnn_result["srnn_euler"])


def test_srnn_windows_on_real_lengths(h36m_dir):
    # S5 walking: 3,000 and 2,521 frames at 50 fps → 1,500 and 1,261 even frames
    t1 = len(np.load(h36m_dir / "S5" / "walking_1.npz")["expmap"][::2])
    t2 = len(np.load(h36m_dir / "S5" / "walking_2.npz")["expmap"][::2])
    subs, starts = srnn_windows(t1, t2)
    rng = np.random.RandomState(1234567890)
    expected = [rng.randint(16, t - 150) for _ in range(4) for t in (t1, t2)]
    assert starts.tolist() == expected and subs.tolist() == [1, 2] * 4


def test_h36m_256_sampler_extends_the_8_draws(h36m_dir):
    with pytest.warns(UserWarning):
        s8 = protocol_samples(h36m_dir, "h36m-srnn")
        s256 = protocol_samples(h36m_dir, "h36m-256")
    walk8 = s8.target[s8.actions == "walking"]
    walk256 = s256.target[s256.actions == "walking"]
    assert len(walk256) == 256
    np.testing.assert_array_equal(walk256[:8], walk8)


def test_baseline_cli_writes_json(h36m_dir, tmp_path, capsys):
    out = tmp_path / "zv.json"
    assert (
        main(["baseline", "zero-velocity", "--protocol", "h36m-srnn", "--data", str(h36m_dir), "--json", str(out)]) == 0
    )
    result = json.loads(out.read_text())
    assert set(result) >= {"protocol", "n_samples", "per_frame", "until", "srnn_euler"}
    assert len(result["per_frame"]["euler"]) == 25 and len(result["per_frame"]["pck"]) == 9
    assert "walking" in capsys.readouterr().out
