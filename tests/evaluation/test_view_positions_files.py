"""``view`` reads the positions files that ``score`` takes, completed as they are scored."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
import torch

from posecast.cli import main
from posecast.evaluation.viewer import collect_view
from posecast.evaluation.window_export import protocol_windows
from posecast.metrics import complete_positions
from posecast.skeleton import get_skeleton

SKEL = get_skeleton("h36m")
P = list(SKEL.position_joints)


@pytest.fixture(scope="module")
def windows(small_h36m_store):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # 2 of 15 actions
        w = protocol_windows(small_h36m_store, "h36m-3d-8")
    n = 6
    pred = np.repeat(w.seed[:n, -1:], w.target.shape[1], axis=1)  # (n, T, 32, 3) mm
    return pred, w.target[:n], w.seed[:n], w.actions[:n]


LAYOUTS = {
    "(N, T, 32, 3)": lambda x: x,
    "(N, T, 96)": lambda x: x.reshape(*x.shape[:2], -1),
    "(N, T, 22, 3)": lambda x: x[:, :, P],
    "(N, T, 66)": lambda x: x[:, :, P].reshape(*x.shape[:2], -1),
}


@pytest.mark.parametrize("target_layout", LAYOUTS)
@pytest.mark.parametrize("pred_layout", LAYOUTS)
@pytest.mark.parametrize("protocol", [None, "h36m-3d-256"])
def test_every_positions_layout_of_score_is_viewed_as_scored(windows, tmp_path, pred_layout, target_layout, protocol):
    pred, target, seed, actions = windows
    path = tmp_path / "p.npz"
    np.savez(path, pred=LAYOUTS[pred_layout](pred), target=LAYOUTS[target_layout](target), seed=seed, actions=actions)
    view = collect_view([path], skeleton=None if protocol else "h36m", protocol=protocol)
    assert view.units == "mm" and view.error_joints == tuple(P) and view.fps == 25
    given = LAYOUTS[target_layout](target)
    truth = torch.from_numpy(given.reshape(*given.shape[:2], -1, 3)).double()
    truth = complete_positions(truth, truth, SKEL)  # 22 true joints: the others at the origin, as scored
    drawn = complete_positions(torch.from_numpy(pred).double(), truth, SKEL).numpy()
    for n, window in enumerate(view.windows):
        assert window.action == actions[n]
        np.testing.assert_allclose(window.truth, truth[n].numpy(), atol=1e-4)
        np.testing.assert_allclose(window.predictions["p"], drawn[n], atol=1e-4)
        np.testing.assert_allclose(window.seed, seed[n], atol=1e-4)


def test_the_cli_writes_a_page_of_a_positions_file(windows, tmp_path):
    pred, target, _, _ = windows
    np.savez(tmp_path / "p.npz", pred=pred.reshape(*pred.shape[:2], -1), target=target)
    assert main(["view", str(tmp_path / "p.npz"), "--skeleton", "h36m", "--out", str(tmp_path / "v.html")]) == 0
    assert (tmp_path / "v.html").stat().st_size > 0


def test_rotation_rows_stay_rotations(tmp_path):
    """96 values a frame of exp-maps (every joint) are still read as rotations."""
    rng = np.random.default_rng(0)
    rows = (0.2 * rng.standard_normal((2, 4, 96))).astype(np.float32)
    np.savez(tmp_path / "r.npz", pred=rows, target=rows)
    view = collect_view([tmp_path / "r.npz"], skeleton="h36m")
    assert view.units == "thigh units"
