"""``posecast render`` and ``posecast export``: predictions files, motion files, one-line errors with exit 2."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from matplotlib.image import imread

from posecast.cli import main
from posecast.data.formats.bvh import read_bvh, write_bvh
from posecast.rotations import expmap_to_rotmat
from posecast.skeleton import get_skeleton


@pytest.fixture()
def predictions(tmp_path):
    """A predictions file in the 'posecast score' layout: SMPL rotmat, 2 samples, 4 seed + 6 target frames."""
    skel = get_skeleton("smpl")
    rng = np.random.default_rng(0)

    def flat(n, t):
        rot = expmap_to_rotmat(torch.as_tensor(rng.normal(scale=0.3, size=(n, t, skel.num_major, 3))))
        return rot.reshape(n, t, -1).numpy()

    path = tmp_path / "pred.npz"
    np.savez(path, pred=flat(2, 6), target=flat(2, 6), seed=flat(2, 4))
    return path


def one_line_error(capsys) -> str:
    err = capsys.readouterr().err
    assert err.count("\n") == 1, err
    return err


def test_render_prediction_png(tmp_path, predictions):
    out = tmp_path / "p.png"
    assert (
        main(["render", str(predictions), "--skeleton", "smpl", "--sample", "1", "--every", "3", "--out", str(out)])
        == 0
    )
    assert imread(out).shape[:2] == (2 * 300, 3 * 300)  # seed + frames 2, 5; rows prediction, ground truth


def test_export_prediction_bvh(tmp_path, predictions):
    out = tmp_path / "p.bvh"
    assert main(["export", "bvh", str(predictions), "--skeleton", "smpl", "--out", str(out)]) == 0
    motion = read_bvh(out)
    assert motion.skeleton == "smpl" and motion.num_frames == 4 + 6 and motion.fps == pytest.approx(60)


def test_render_bvh_sequence_gif(tmp_path):
    skel = get_skeleton("h36m")
    expmap = np.random.default_rng(1).normal(scale=0.3, size=(8, skel.num_joints, 3))
    bvh = write_bvh(tmp_path / "s.bvh", expmap, skeleton=skel, fps=25)
    out = tmp_path / "s.gif"
    assert main(["render", str(bvh), "--start", "2", "--frames", "5", "--out", str(out)]) == 0
    from PIL import Image

    with Image.open(out) as gif:
        assert gif.n_frames == 5


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["render", "{tmp}/missing.npz", "--out", "{tmp}/x.png"], "file not found"),
        (["export", "bvh", "{tmp}/missing.bvh", "--out", "{tmp}/x.bvh"], "file not found"),
        (["render", "{pred}", "--out", "{tmp}/x.png"], "needs --skeleton"),
        (["render", "{pred}", "--skeleton", "smpl", "--sample", "5", "--out", "{tmp}/x.png"], "outside the 2 samples"),
        (["render", "{pred}", "--skeleton", "h36m", "--out", "{tmp}/x.png"], "values a frame"),
        (["render", "{pred}", "--skeleton", "smpl", "--out", "{tmp}/x.jpg"], "must be .png, .gif or .mp4"),
        (["export", "bvh", "{pred}", "--skeleton", "smpl", "--out", "{tmp}/x.txt"], "must end in .bvh"),
    ],
    ids=[
        "render-missing",
        "export-missing",
        "no-skeleton",
        "sample",
        "wrong-skeleton",
        "render-suffix",
        "export-suffix",
    ],
)
def test_bad_input_exits_2_with_one_line(tmp_path, predictions, capsys, argv, message):
    argv = [a.format(tmp=tmp_path, pred=predictions) for a in argv]
    assert main(argv) == 2
    assert message in one_line_error(capsys)


def test_render_real_h36m_file(tmp_path, h36m_dir):
    out = tmp_path / "walk.png"
    assert (
        main(
            [
                "render",
                str(h36m_dir / "S5" / "walking_1.npz"),
                "--start",
                "100",
                "--frames",
                "20",
                "--every",
                "10",
                "--out",
                str(out),
            ]
        )
        == 0
    )
    assert imread(out).shape[:2] == (300, 3 * 300)  # frames 0, 10 and the last (19)


def test_render_checkpoint_prediction_on_frames_of_a_file(tmp_path):
    """A zero-velocity checkpoint predicts from 50 seed frames of a BVH file (h36m, 25 fps): a PNG comes out."""
    from posecast.data.normalization import Normalizer
    from posecast.forecaster import Forecaster
    from posecast.models import build_model, model_config

    skel = get_skeleton("h36m")
    config = model_config(backbone="zero_velocity")
    normalizer = Normalizer("none").fit(np.zeros((4, skel.num_major * 3), np.float32))
    model = build_model(config, skeleton="h36m", rep="expmap")
    ckpt = Forecaster(model, model_config=config, skeleton="h36m", rep="expmap", normalizer=normalizer).save(
        tmp_path / "zv.pt"
    )
    expmap = np.random.default_rng(2).normal(scale=0.2, size=(80, skel.num_joints, 3))
    bvh = write_bvh(tmp_path / "s.bvh", expmap, skeleton=skel, fps=25)
    out = tmp_path / "ck.png"
    argv = ["render", str(bvh), "--checkpoint", str(ckpt), "--start", "2", "--every", "25", "--out", str(out)]
    assert main(argv) == 0
    assert imread(out).shape[:2] == (2 * 300, 2 * 300)  # seed + the 25th (last) target frame


def test_render_checkpoint_draws_prediction_and_truth_in_one_frame(tmp_path):
    """SMPL models do not predict the root: the ground truth and seed are drawn with the same
    (identity) root as the prediction, so a zero-velocity prediction starts at the last seed pose."""
    from posecast.data.normalization import Normalizer
    from posecast.data.store import StoreWriter
    from posecast.data.synthetic import generate
    from posecast.evaluation.clips import checkpoint_clip
    from posecast.forecaster import Forecaster
    from posecast.models import build_model, model_config

    skel = get_skeleton("smpl")
    with StoreWriter(tmp_path / "store", dataset="amass", skeleton="smpl", fps=60.0) as writer:
        for i, motion in enumerate(generate(2, seed=0, length=200)):
            motion.expmap[:, 0] = [1.2, 0.3, -0.4]  # a turned root, as real AMASS data has
            writer.add(motion, name=f"s{i}", split=("train", "test")[i], source=f"s{i}")
    config = model_config(backbone="zero_velocity")
    normalizer = Normalizer("none").fit(np.zeros((4, skel.num_major * 9), np.float32))
    model = build_model(config, skeleton="smpl", rep="rotmat")
    ckpt = Forecaster(model, model_config=config, skeleton="smpl", rep="rotmat", normalizer=normalizer).save(
        tmp_path / "zv.pt"
    )
    clip = checkpoint_clip(ckpt, protocol="amass-spl", data=tmp_path / "store", sample=0)
    torch.testing.assert_close(clip.tracks["prediction"][0], clip.seed[-1])
    torch.testing.assert_close(clip.tracks["ground truth"][:, 0], torch.eye(3, dtype=torch.float64).expand(60, 3, 3))
