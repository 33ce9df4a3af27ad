"""Every backbone that takes positions (``xyz``), with every head, and the SPL's tree over the position joints."""

from __future__ import annotations

import pytest
import torch

from posecast.errors import InputError
from posecast.models import build_model, list_heads, list_models, model_config, model_entry
from posecast.models.heads import spl_inputs
from posecast.skeleton import SKELETON_NAMES, get_skeleton

POSITION_BACKBONES = [name for name in list_models() if "xyz" in model_entry(name).representations]


@pytest.mark.parametrize("skeleton", SKELETON_NAMES)
@pytest.mark.parametrize("name", POSITION_BACKBONES)
@pytest.mark.parametrize("head", list_heads())
def test_positions_models_predict_the_position_joints(name, head, skeleton):
    skel = get_skeleton(skeleton)
    cfg = model_config(
        backbone=name,
        head=head,
        rnn={"hidden": 8, "embed": 6},
        seq2seq={"hidden": 8},
        dense={"hidden": 10},
        spl={"hidden": 4},
        simlpe={"frames": 4, "blocks": 2, "out": 2},
    )
    torch.manual_seed(0)
    model = build_model(cfg, skeleton=skel, rep="xyz")
    assert model.num_joints == len(skel.position_joints) and model.feature_size == 3 * len(skel.position_joints)
    seed, target = torch.randn(2, 4, model.feature_size), torch.randn(2, 3, model.feature_size)
    out = model(seed, target)
    assert out.pred.shape == out.target.shape and torch.isfinite(out.pred).all()
    assert model.predict(seed, 5).shape == (2, 5, model.feature_size)


def test_quaternet_refuses_positions():
    with pytest.raises(InputError, match=r"model 'quaternet' supports the representations \['quat'\], not rep='xyz'"):
        build_model(model_config(backbone="quaternet"), skeleton="h36m", rep="xyz")


def test_the_spl_over_positions_reads_each_joints_nearest_predicted_ancestor():
    skel = get_skeleton("h36m")
    joints = skel.position_joints
    inputs = spl_inputs(skel.position_parents, variant="sparse")
    for k, reads in enumerate(inputs):
        ancestor = skel.parents[joints[k]]
        while ancestor >= 0 and ancestor not in joints:
            ancestor = skel.parents[ancestor]
        assert reads == ((joints.index(ancestor),) if ancestor >= 0 else ())
    # H3.6M: the knee (3) reads the hip (2), the neck (13) the upper spine (12); the hips and the spine root the tree
    assert inputs[joints.index(3)] == (joints.index(2),) and inputs[joints.index(13)] == (joints.index(12),)
    assert inputs[joints.index(2)] == () and inputs[joints.index(12)] == ()
