"""Positions (``xyz``): a backbone that cannot take them refuses them, and the SPL's tree over the position joints
(every backbone × head × skeleton on positions: `test_models.py::test_positions_models_predict_the_position_joints`)."""

from __future__ import annotations

import pytest

from posecast.errors import InputError
from posecast.models import build_model, model_config
from posecast.models.heads import spl_inputs
from posecast.skeleton import get_skeleton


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
