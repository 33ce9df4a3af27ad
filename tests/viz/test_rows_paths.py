"""A predictions file of the dataset's raw exp-map rows (H3.6M 99, CMU 117, …) renders,
exports and views as it scores — each path draws the rotations ``posecast score`` uses."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import torch

import posecast.data.formats.bvh as bvh
import posecast.evaluation.families as families
import posecast.evaluation.viewer as viewer
import posecast.viz.render as render
from posecast.cli import main
from posecast.data.rows import expmap_joints_to_rows
from posecast.evaluation.protocols import PROTOCOLS
from posecast.evaluation.resolve import default_protocol, family_of
from posecast.rotations import expmap_to_rotmat, project_to_rotation
from posecast.skeleton import SKELETON_NAMES, get_skeleton

_SAMPLE = 1


def _spy_family_score(monkeypatch, name: str) -> list:
    """Record the arguments of every call of metric family ``name``'s ``score`` (which still scores)."""
    calls, real = [], families.FAMILIES[name]

    def score(*args, **kwargs):
        calls.append((args, kwargs))
        return real.score(*args, **kwargs)

    monkeypatch.setitem(families.FAMILIES, name, dataclasses.replace(real, score=score))
    return calls


def _spy(monkeypatch, module, name: str) -> list:
    """Record the arguments of every call of ``module.name`` (which still runs)."""
    calls, real = [], getattr(module, name)

    def spy(*args, **kwargs):
        calls.append((args, kwargs))
        return real(*args, **kwargs)

    monkeypatch.setattr(module, name, spy)
    return calls


# the skeletons a rotation protocol scores (smpl_p3d0 only has positions protocols)
ROTATION_SKELETONS = [
    n
    for n in SKELETON_NAMES
    if any(p.skeleton == n and family_of(p).representation == "rotmat" for p in PROTOCOLS.values())
]


@pytest.mark.parametrize("name", ROTATION_SKELETONS)
def test_raw_rows_render_export_and_view_as_they_score(tmp_path, monkeypatch, name):
    skel = get_skeleton(name)
    rng = np.random.default_rng(3)

    def rows(frames):  # the dataset's raw rows: root position, then every joint's exp-map
        joints = rng.normal(scale=0.4, size=(2, frames, skel.num_joints, 3))
        return expmap_joints_to_rows(joints, root_position=rng.normal(size=(2, frames, 3)))

    target = rows(6)
    pred = target + np.concatenate([np.zeros((2, 6, 3)), rng.normal(scale=0.1, size=(2, 6, 3 * skel.num_joints))], -1)
    path = tmp_path / "rows.npz"
    np.savez(path, pred=pred, target=target, seed=rows(4))
    assert pred.shape[-1] == 3 + 3 * skel.num_joints

    scored = _spy_family_score(monkeypatch, "rotation")  # what `posecast score` runs on these rows
    protocol = default_protocol(name).name
    assert main(["score", "--protocol", protocol, "--pred", str(path), "--json", str(tmp_path / "s.json")]) == 0
    (score_pred, score_target), options = scored[0]
    # what the metrics see (docs/protocols/rotation.md#the-metrics): the prediction projected to rotations
    used = {
        "prediction": project_to_rotation(score_pred[_SAMPLE]),
        "ground truth": score_target[_SAMPLE],
        "seed": options["seed"][_SAMPLE],
    }
    expected = expmap_to_rotmat(torch.from_numpy(pred[_SAMPLE, :, 3:]).unflatten(-1, (-1, 3)))
    torch.testing.assert_close(used["prediction"], expected)  # joint j is columns 3+3j … 5+3j

    drawn = _spy(monkeypatch, render, "render")
    common = ["--skeleton", name, "--sample", str(_SAMPLE)]
    assert main(["render", str(path), *common, "--up", "+y", "--out", str(tmp_path / "r.png")]) == 0
    (_, tracks), options = drawn[0]
    for label in ("prediction", "ground truth"):
        torch.testing.assert_close(torch.from_numpy(tracks[label]), skel.forward_kinematics(used[label]))
    torch.testing.assert_close(torch.from_numpy(options["seed"]), skel.forward_kinematics(used["seed"]))

    written = _spy(monkeypatch, bvh, "write_bvh")
    assert main(["export", "bvh", str(path), *common, "--out", str(tmp_path / "e.bvh")]) == 0
    exported = expmap_to_rotmat(torch.from_numpy(written[0][0][1]))
    torch.testing.assert_close(exported, torch.cat([used["seed"], used["prediction"]]))

    viewed = _spy(monkeypatch, viewer, "write_view")
    assert main(["view", str(path), "--skeleton", name, "--up", "+y", "--out", str(tmp_path / "v.html")]) == 0
    window = viewed[0][0][1].windows[_SAMPLE]
    torch.testing.assert_close(
        torch.from_numpy(window.predictions["rows"]), skel.forward_kinematics(used["prediction"])
    )
    torch.testing.assert_close(torch.from_numpy(window.truth), skel.forward_kinematics(used["ground truth"]))
    torch.testing.assert_close(torch.from_numpy(window.seed), skel.forward_kinematics(used["seed"]))
