"""`posecast score` infers the representation from the values a frame."""

import numpy as np
import pytest
import roma
import torch

from posecast.cli import main
from posecast.data.rows import infer_rep
from posecast.errors import InputError
from posecast.evaluation import score
from posecast.rotations import REPRESENTATION_SIZES, convert
from posecast.skeleton import SKELETON_NAMES, get_skeleton


@pytest.mark.parametrize("name", SKELETON_NAMES)
def test_every_count_names_one_representation(name):
    skeleton = get_skeleton(name)
    for rep, d in REPRESENTATION_SIZES.items():
        assert infer_rep(skeleton.num_major * d, skeleton=skeleton) == rep
        assert infer_rep(skeleton.num_joints * d, skeleton=skeleton) == rep
    with pytest.raises(InputError, match="values a frame"):
        infer_rep(7, skeleton=skeleton)


def test_inferred_equals_explicit():
    torch.manual_seed(0)
    target = roma.random_rotmat((3, 24, 15), dtype=torch.float64)
    pred = target @ roma.rotvec_to_rotmat(0.1 * torch.randn(3, 24, 15, 3, dtype=torch.float64))
    for rep in ("rotmat", "quat", "expmap"):
        p, t = (convert(x.flatten(-2), "rotmat", rep).flatten(-2).numpy() for x in (pred, target))
        explicit = score(p, t, protocol="amass-spl", rep=rep)
        inferred = score(p, t, protocol="amass-spl", rep=None)
        assert inferred["until"] == explicit["until"], rep


def test_cli_scores_martinez_rows_without_rep(tmp_path, capsys):
    rng = np.random.default_rng(0)
    target = rng.normal(scale=0.3, size=(4, 25, 99))
    pred = target + rng.normal(scale=0.05, size=target.shape)
    path = tmp_path / "rows.npz"
    np.savez(path, pred=pred, target=target)
    assert main(["score", "--protocol", "h36m-srnn", "--pred", str(path), "--json", str(tmp_path / "r.json")]) == 0
    explicit = score(pred, target, protocol="h36m-srnn", rep="expmap")
    import json

    assert json.loads((tmp_path / "r.json").read_text())["srnn_euler"]["all"] == pytest.approx(
        explicit["srnn_euler"]["all"]
    )


@pytest.mark.parametrize("name", SKELETON_NAMES)
def test_raw_rows_are_inferred_as_exp_maps(name):
    """A dataset's raw rows (root position, then every joint's exp-map: H3.6M 99, CMU 117) are exp-maps."""
    skeleton = get_skeleton(name)
    assert infer_rep(3 + 3 * skeleton.num_joints, skeleton=skeleton) == "expmap"
