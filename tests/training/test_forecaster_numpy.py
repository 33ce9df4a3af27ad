"""Numpy in gives numpy out; predict_positions returns every joint, or the predicted ones."""

import numpy as np
import pytest
import torch

from posecast.data.normalization import Normalizer
from posecast.errors import InputError
from posecast.forecaster import Forecaster
from posecast.models import build_model, model_config
from posecast.rotations import expmap_to_rotmat
from posecast.skeleton import SKELETON_NAMES, get_skeleton


def _forecaster(skeleton: str, rep: str) -> Forecaster:
    cfg = model_config(backbone="rnn", head="dense", rnn={"cell": "gru", "hidden": 16, "embed": 8}, dense={"hidden": 8})
    torch.manual_seed(0)
    model = build_model(cfg, skeleton=skeleton, rep=rep)
    return Forecaster(
        model, model_config=cfg, skeleton=skeleton, rep=rep, normalizer=Normalizer.identity(model.feature_size)
    )


def _seed(skeleton: str) -> torch.Tensor:
    torch.manual_seed(1)
    return 0.3 * torch.randn(2, 6, get_skeleton(skeleton).num_joints, 3)


@pytest.mark.parametrize("method", ["predict_features", "predict", "predict_positions"])
def test_numpy_in_numpy_out_torch_in_torch_out(method):
    forecaster = _forecaster("h36m", "rotmat")
    seed = _seed("h36m")
    from_torch = getattr(forecaster, method)(seed, 3)
    from_numpy = getattr(forecaster, method)(seed.numpy(), 3)
    assert isinstance(from_torch, torch.Tensor) and isinstance(from_numpy, np.ndarray)
    np.testing.assert_array_equal(from_numpy, from_torch.numpy())
    assert isinstance(getattr(forecaster, method)(seed.flatten(-2).numpy(), 3), np.ndarray)  # flat rows too


@pytest.mark.parametrize("skeleton", SKELETON_NAMES)
def test_all_joints_are_the_forward_kinematics_of_every_joint(skeleton):
    """A rotation model's positions of all J joints are its FK; the P predicted ones a subset of them."""
    forecaster, skel = _forecaster(skeleton, "rotmat"), get_skeleton(skeleton)
    seed = _seed(skeleton)
    full = forecaster.predict_positions(seed, 3)
    predicted = forecaster.predict_positions(seed, 3, joints="predicted")
    assert full.shape == (2, 3, skel.num_joints, 3) and predicted.shape == (2, 3, len(skel.position_joints), 3)
    fk = skel.positions_mm(skel.full_from_major(forecaster.predict(seed, 3).double()))
    torch.testing.assert_close(full, fk)
    torch.testing.assert_close(predicted, fk[..., list(skel.position_joints), :])


@pytest.mark.parametrize("skeleton", ["h36m", "cmu"])
def test_a_positions_model_gets_the_fixed_joints_at_rest_and_the_twins_copied(skeleton):
    forecaster, skel = _forecaster(skeleton, "xyz"), get_skeleton(skeleton)
    full = forecaster.predict_positions(_seed(skeleton).numpy(), 4)
    predicted = forecaster.predict_positions(_seed(skeleton).numpy(), 4, joints="predicted")
    assert full.shape == (2, 4, skel.num_joints, 3) and predicted.shape[-2] == len(skel.position_joints)
    np.testing.assert_array_equal(full[..., list(skel.position_joints), :], predicted)
    for joint, twin in skel.coinciding:
        np.testing.assert_array_equal(full[..., joint, :], full[..., twin, :])
    rest = skel.positions_mm(expmap_to_rotmat(torch.zeros(skel.num_joints, 3, dtype=torch.float64))).numpy()
    fixed = [j for j in range(skel.num_joints) if j not in skel.position_joints and j not in dict(skel.coinciding)]
    assert fixed  # the root and the joints that hang from it alone
    np.testing.assert_allclose(full[..., fixed, :], np.broadcast_to(rest[fixed], full[..., fixed, :].shape), atol=1e-4)


def test_an_unknown_joint_set_is_refused():
    with pytest.raises(InputError, match="joints must be one of all, predicted"):
        _forecaster("h36m", "rotmat").predict_positions(_seed("h36m"), 2, joints="major")
