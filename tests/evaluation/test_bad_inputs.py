"""Bad input to the scoring commands: one-line InputError (exit code 2), never a traceback."""

import numpy as np
import pytest

from posecast.cli import main
from posecast.errors import InputError
from posecast.evaluation import score
from posecast.evaluation.samples import protocol_samples


def _identity(n, t, joints=15):
    return np.tile(np.eye(3).ravel(), (n, t, joints))


def test_empty_predictions_are_an_input_error(tmp_path, capsys):
    eye = _identity(0, 60)
    with pytest.raises(InputError, match="nothing to score"):
        score(eye, eye, protocol="amass-spl", rep="rotmat")
    path = tmp_path / "empty.npz"
    np.savez(path, pred=eye, target=eye)
    assert main(["score", "--protocol", "amass-spl", "--pred", str(path)]) == 2
    assert len(capsys.readouterr().err.strip().splitlines()) == 1


def test_skeleton_must_match_the_protocol():
    eye = _identity(2, 25, joints=21)  # H3.6M major joints
    with pytest.raises(InputError, match="scores the smpl skeleton"):
        score(eye, eye, protocol="amass-spl", skeleton="h36m", rep="rotmat")
    eye = _identity(2, 25)
    with pytest.raises(InputError, match="scores the h36m skeleton"):
        score(eye, eye, protocol="h36m-srnn", skeleton="smpl", rep="rotmat")


def test_target_frames_outside_the_window_are_refused(tmp_path):
    from posecast.data.synthetic import write_synthetic_store

    store = write_synthetic_store(tmp_path / "store", 8, seed=1, length=300)
    for frames in (0, -5, 61):
        with pytest.raises(InputError, match="target-frames"):
            protocol_samples(store, "amass-spl", target_frames=frames)
    assert protocol_samples(store, "amass-spl", target_frames=24).target.shape[1] == 24


def test_h36m_sequence_too_short_for_srnn_windows(tmp_path):
    (tmp_path / "S5").mkdir()
    rows = np.zeros((300, 99))  # 150 frames at 25 fps: randint(16, 150 − 150) has no value
    for sub in (1, 2):
        np.savetxt(tmp_path / "S5" / f"walking_{sub}.txt", rows, delimiter=",")
    with pytest.raises(InputError, match="walking_1 has 150 frames"):
        protocol_samples(tmp_path, "h36m-srnn")
