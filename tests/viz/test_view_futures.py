"""The K futures of a stochastic model in ``posecast view`` and ``posecast render``: every future of a window on the
page (drawn faint), the best of them by ADE as the model's figure, the ground truth apart, upright, and the windows
table's error the number ``evaluate`` scores for the window."""

from __future__ import annotations

import json
import warnings

import numpy as np
import pytest
from matplotlib.image import imread

from posecast.cli import main
from posecast.evaluation.clips import checkpoint_clip, render_clip
from posecast.evaluation.runner import evaluate_samples
from posecast.evaluation.samples import protocol_samples
from posecast.evaluation.viewer import collect_view, forecasters_view_set
from posecast.forecaster import Forecaster
from posecast.skeleton import get_skeleton
from posecast.viz.render import positions_up
from posecast.viz.view import page_data, up_rotation

from .test_view import decode_positions, page_json


def _quiet(fn, *args, **kwargs):
    with warnings.catch_warnings():  # the small store's windows are not the benchmark's: said, not wanted here
        warnings.simplefilter("ignore")
        return fn(*args, **kwargs)


def _ade(futures: np.ndarray, truth: np.ndarray, joints: list[int]) -> np.ndarray:
    """Written out: each future's mean over frames of the norm of the whole pose vector of the scored joints."""
    diff = (futures[:, :, joints] - truth[None, :, joints]).reshape(len(futures), len(truth), -1)
    return np.sqrt((diff**2).sum(-1)).mean(-1)


def test_the_page_holds_every_future_and_the_best_of_them_in_front(futures_inputs):
    view_set = _quiet(
        collect_view,
        [futures_inputs["checkpoint"]],
        data=str(futures_inputs["store"]),
        protocol="humaneva-dlow",
        baselines=["zero-velocity"],
        windows=4,
    )
    data = page_data(view_set)
    assert data["models"] == ["stars", "zero-velocity"] and data["futures"] == [50, 0]  # a baseline: one future
    assert "best future" in data["window_error"] and data["units"] == "m"
    blocks = decode_positions(data)
    per_window = 2 + 2 + 50  # seed, truth, two models' figures, the 50 futures of STARS
    assert len(blocks) == 4 * per_window
    joints = list(view_set.skeleton.position_joints)
    for n, (window, shown) in enumerate(zip(view_set.windows, data["windows"])):
        futures = window.futures["stars"]
        assert futures.shape == (50, *window.truth.shape) and "zero-velocity" not in window.futures
        ade = _ade(futures, window.truth, joints)
        best = int(np.argmin(ade))
        np.testing.assert_array_equal(window.predictions["stars"], futures[best])
        assert shown["errors"]["stars"] == pytest.approx(ade[best], rel=1e-6)
        decoded = np.stack(blocks[n * per_window + 4 : (n + 1) * per_window])
        np.testing.assert_allclose(decoded, futures, atol=0.51 * data["step"])  # the page draws these
    # upright: the spine and head stand along the page's +y, whichever axis the data stands along
    assert positions_up(np.stack([w.truth for w in view_set.windows]), view_set.skeleton) == "+y"


@pytest.mark.parametrize("up", ["+x", "-x", "+y", "-y", "+z", "-z"])
def test_the_up_axis_of_positions_is_where_the_spine_and_head_stand(up):
    skeleton = get_skeleton("humaneva15")
    rng = np.random.default_rng(0)
    pose = rng.normal(scale=0.05, size=(7, 15, 3))  # a small jitter about the pelvis, 7 frames
    pose[:, [1, 14], 1] += [0.45, 0.7]  # thorax and head above the pelvis along +y; the legs below it
    pose[:, [9, 10, 12, 13], 1] -= [0.4, 0.8, 0.4, 0.8]
    stood = pose @ up_rotation(up)  # the body standing along the data axis ``up``
    assert positions_up(stood, skeleton) == up


def test_over_all_windows_the_viewer_scores_each_window_as_evaluate_does(futures_inputs):
    stars = Forecaster.load(futures_inputs["checkpoint"])
    samples = _quiet(protocol_samples, futures_inputs["store"], "humaneva-dlow")
    view_set = forecasters_view_set({"stars": stars}, samples, windows=len(samples.seed))
    result = evaluate_samples(stars, samples)
    np.testing.assert_allclose(
        [w.errors["stars"] for w in view_set.windows], result["windows"]["ade"], rtol=1e-6, atol=1e-9
    )
    best = [
        int(np.flatnonzero((w.futures["stars"] == w.predictions["stars"]).all((1, 2, 3)))[0]) for w in view_set.windows
    ]
    assert best == result["windows"]["best_sample"]


def test_samples_sets_k_and_belongs_to_stochastic_protocols(futures_inputs, view_inputs, tmp_path, capsys):
    out = tmp_path / "five.html"
    argv = ["view", str(futures_inputs["checkpoint"]), "--data", str(futures_inputs["store"])]
    assert (
        _quiet(main, [*argv, "--protocol", "humaneva-dlow", "--samples", "5", "--windows", "2", "--out", str(out)]) == 0
    )
    data = page_json(out.read_text())
    assert data["futures"] == [5] and len(data["windows"]) == 2
    capsys.readouterr()
    bad = ["view", str(view_inputs["checkpoints"][0]), "--data", str(view_inputs["store"].path), "--protocol"]
    assert main([*bad, "amass-spl", "--samples", "5", "--out", str(tmp_path / "x.html")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--samples: protocol amass-spl predicts one future a window" in err[0]


def _drawn(path) -> np.ndarray:
    return (imread(path)[..., :3] * 255).round().astype(int)


def test_a_render_draws_the_futures_faint_under_the_best(futures_inputs, tmp_path):
    clip = _quiet(
        checkpoint_clip,
        futures_inputs["checkpoint"],
        protocol="humaneva-dlow",
        data=str(futures_inputs["store"]),
        sample=3,
    )
    assert clip.futures["prediction"].shape == (50, 60, 15, 3) and not clip.tracks
    best = clip.positions["prediction"]
    assert any((f == best).all() for f in clip.futures["prediction"])
    with_futures = _drawn(render_clip(clip, tmp_path / "k.png", every=30))
    clip.futures = {}
    alone = _drawn(render_clip(clip, tmp_path / "one.png", every=30))
    assert with_futures.shape == alone.shape
    changed = np.abs(with_futures - alone).max(-1) > 12
    height = alone.shape[0] // 2  # two rows: the prediction, then the ground truth
    assert changed[:height].sum() > 500 and changed[height:].sum() == 0  # the futures, in the prediction's row only
    # faint: most added pixels stay nearer white than the model's full colour (#1f77b4) is (where many futures
    # agree they add up, and the panel's name says "best of 50")
    added = with_futures[:height][changed[:height]]
    assert np.median((255 - added).mean(-1)) < 0.5 * (255 - np.array([0x1F, 0x77, 0xB4])).mean()


def test_render_and_export_of_a_stochastic_checkpoint_through_the_command_line(futures_inputs, tmp_path, capsys):
    argv = ["--checkpoint", str(futures_inputs["checkpoint"]), "--protocol", "humaneva-dlow"]
    data = ["--data", str(futures_inputs["store"])]
    assert _quiet(main, ["render", *argv, *data, "--sample", "1", "--out", str(tmp_path / "r.gif")]) == 0
    assert (tmp_path / "r.gif").stat().st_size > 0
    capsys.readouterr()
    for command, extra, message in [
        ("render", ["--sample", "99"], "--sample 99 is outside the 12 windows"),
        ("render", [], None),
        ("export", ["--sample", "0"], "holds joint positions; export bvh writes rotations"),
    ]:
        if message is None:  # no --data: the windows cannot be drawn
            rc = main(["render", *argv, "--out", str(tmp_path / "x.png")])
            message = "draws K futures of its windows; give --data"
        else:
            head = ["export", "bvh"] if command == "export" else ["render"]
            out = str(tmp_path / ("x.bvh" if command == "export" else "x.png"))
            rc = _quiet(main, [*head, *argv, *data, *extra, "--out", out])
        err = capsys.readouterr().err.strip().splitlines()
        assert rc == 2 and len(err) == 1 and message in err[0], (command, err)


def test_a_file_of_k_futures_draws_them_and_scores_each_window_as_score_does(futures_inputs, tmp_path):
    """A predictions file of another codebase (pred (N, K, T, J, 3) m beside the windows' target): the page holds its
    K futures, the best of them in front, and each window's error is ``posecast score``'s per-window ADE."""
    store = str(futures_inputs["store"])
    argv = ["windows", "--protocol", "humaneva-dlow", "--data", store, "--out", str(tmp_path / "w.npz")]
    assert _quiet(main, argv) == 0
    w = dict(np.load(tmp_path / "w.npz"))
    rng = np.random.default_rng(4)
    offsets = rng.normal(scale=0.05, size=(1, 6, 1, 14, 3)).astype(np.float32)  # K = 6 futures
    pred = np.repeat(w["seed"][:, None, -1:], 60, axis=2) + offsets  # (12, 6, 60, 14, 3) m
    np.savez(tmp_path / "preds.npz", pred=pred, target=w["target"], seed=w["seed"])
    out = tmp_path / "files.html"
    assert _quiet(main, ["view", str(tmp_path / "preds.npz"), "--protocol", "humaneva-dlow", "--out", str(out)]) == 0
    data = page_json(out.read_text())
    assert data["futures"] == [6] and len(data["windows"]) == 12 and data["units"] == "m"
    view_set = _quiet(collect_view, [tmp_path / "preds.npz"], protocol="humaneva-dlow", windows=12)
    score = ["score", "--protocol", "humaneva-dlow", "--pred", str(tmp_path / "preds.npz"), "--data", store]
    assert _quiet(main, [*score, "--json", str(tmp_path / "s.json")]) == 0
    scored = json.loads((tmp_path / "s.json").read_text())["windows"]
    np.testing.assert_allclose([v.errors["preds"] for v in view_set.windows], scored["ade"], rtol=1e-6)
    for window, k in zip(view_set.windows, scored["best_sample"]):
        np.testing.assert_array_equal(window.predictions["preds"], window.futures["preds"][k])
    assert positions_up(np.stack([v.truth for v in view_set.windows]), view_set.skeleton) == "+y"
    assert [w["errors"]["preds"] for w in data["windows"]] == pytest.approx(scored["ade"], rel=1e-6)


@pytest.mark.parametrize(
    ("what", "arrays", "message"),
    [
        ("NaN futures", lambda w, p: {"pred": np.where(p > 0, np.nan, p), "target": w["target"]}, "NaN"),
        ("other windows", lambda w, p: {"pred": p[:5], "target": w["target"]}, "differ in windows or frames"),
        ("no target", lambda w, p: {"pred": p}, "needs 'pred' and 'target'"),
        ("no K axis", lambda w, p: {"pred": p[:, 0], "target": w["target"]}, "a K axis even for one future"),
    ],
)
def test_a_bad_file_of_k_futures_is_one_line(futures_inputs, tmp_path, capsys, what, arrays, message):
    store = str(futures_inputs["store"])
    assert (
        _quiet(main, ["windows", "--protocol", "humaneva-dlow", "--data", store, "--out", str(tmp_path / "w.npz")]) == 0
    )
    w = dict(np.load(tmp_path / "w.npz"))
    pred = np.repeat(w["seed"][:, None, -1:], 60, axis=2)
    np.savez(tmp_path / "bad.npz", **arrays(w, pred))
    capsys.readouterr()
    argv = ["view", str(tmp_path / "bad.npz"), "--protocol", "humaneva-dlow", "--out", str(tmp_path / "v.html")]
    assert _quiet(main, argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "bad.npz" in err[0] and message in err[0], (what, err)
    assert not (tmp_path / "v.html").exists()
