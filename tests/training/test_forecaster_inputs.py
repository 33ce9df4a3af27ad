"""Forecaster.predict takes the dataset's raw rows and can return projected rotations."""

import pytest
import torch

from posecast.data.normalization import Normalizer
from posecast.data.rows import expmap_joints_to_rows
from posecast.data.store import MotionStore
from posecast.forecaster import Forecaster
from posecast.models import build_model, model_config


def _forecaster(skeleton: str, rep: str = "rotmat") -> Forecaster:
    cfg = model_config(backbone="rnn", head="dense", rnn={"cell": "gru", "hidden": 16, "embed": 8}, dense={"hidden": 8})
    torch.manual_seed(0)
    model = build_model(cfg, skeleton=skeleton, rep=rep)
    normalizer = Normalizer.identity(model.feature_size)
    return Forecaster(model, model_config=cfg, skeleton=skeleton, rep=rep, normalizer=normalizer, meta={})


def test_flat_rows_equal_joint_arrays(synthetic_store):
    forecaster = _forecaster("smpl")
    seed = torch.from_numpy(MotionStore.open(synthetic_store).gather([0, 1], [0, 4], 12))  # (2, 12, 24, 3)
    torch.testing.assert_close(forecaster.predict(seed.flatten(-2), 4), forecaster.predict(seed, 4), rtol=0, atol=0)


def test_martinez_rows_on_h36m():
    forecaster = _forecaster("h36m")
    torch.manual_seed(1)
    joints = 0.3 * torch.randn(2, 10, 32, 3)
    rows = expmap_joints_to_rows(joints, root_position=torch.full((2, 10, 3), 7.0))  # (2, 10, 99)
    torch.testing.assert_close(forecaster.predict(rows, 3), forecaster.predict(joints, 3), rtol=0, atol=0)


def test_projected_rotations_are_rotations(synthetic_store):
    forecaster = _forecaster("smpl")
    seed = torch.from_numpy(MotionStore.open(synthetic_store).gather([0], [0], 12))
    raw, projected = forecaster.predict(seed, 4), forecaster.predict(seed, 4, project=True)
    assert raw.shape == projected.shape == (1, 4, 15, 3, 3)
    eye = torch.eye(3).expand_as(projected)
    torch.testing.assert_close(projected @ projected.transpose(-1, -2), eye, atol=1e-5, rtol=0)
    assert bool((torch.linalg.det(projected) > 0).all())


def test_other_shapes_are_still_refused():
    from posecast.errors import InputError

    with pytest.raises(InputError, match=r"\(N, T, 24, 3\)"):
        _forecaster("smpl").predict(torch.zeros(2, 10, 70), 3)
