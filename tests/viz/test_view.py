"""``posecast view`` without a browser: the page's data, its sources, bad inputs, serving."""

from __future__ import annotations

import base64
import dataclasses
import gzip
import json
import re
import socket
import urllib.error
import urllib.request

import numpy as np
import pytest
import torch

from posecast.cli import main
from posecast.data.formats.bvh import write_bvh
from posecast.errors import InputError
from posecast.evaluation.samples import protocol_samples
from posecast.evaluation.viewer import collect_view, pick_windows
from posecast.forecaster import Forecaster
from posecast.metrics import per_frame_metrics
from posecast.rotations import expmap_to_rotmat
from posecast.skeleton import get_skeleton
from posecast.viz.view import ViewSet, ViewWindow, build_page, page_data, serve_view, write_view


def page_json(html: str) -> dict:
    match = re.search(r'<script type="application/json" id="posecast-data">(.*?)</script>', html, re.S)
    return json.loads(match.group(1))


def decode_positions(data: dict) -> list[np.ndarray]:
    """The page's position buffer decoded as the page does it: one (T, J, 3) block per track of each window, then one
    per future of the models of K futures."""
    q = np.frombuffer(gzip.decompress(base64.b64decode(data["positions"])), dtype="<i2")
    joints = len(data["skeleton"]["joints"])
    blocks, offset = [], 0
    for w in data["windows"]:
        tracks = len(data["models"]) + sum(data["futures"])
        for frames in (w["seed_frames"], w["frames"], *([w["frames"]] * tracks)):
            block = q[offset : offset + frames * joints * 3].reshape(frames, joints, 3)
            offset += block.size
            blocks.append(np.cumsum(block, axis=0, dtype=np.int16) * data["step"])  # int16 wrap-around, as in the page
    assert offset == q.size
    return blocks


def test_positions_survive_the_encoding_within_half_a_step(view_inputs):
    view_set = collect_view(view_inputs["checkpoints"], data=str(view_inputs["store"].path), protocol="amass-spl")
    data = page_data(view_set)
    expected = [a for w in view_set.windows for a in (w.seed, w.truth, *w.predictions.values())]
    blocks = decode_positions(data)
    assert len(blocks) == len(expected) == 4 * 4  # 4 windows × (seed, truth, 2 models)
    for got, want in zip(blocks, expected):
        np.testing.assert_allclose(
            got, np.clip(want, -32000 * data["step"], 32000 * data["step"]), atol=0.51 * data["step"]
        )
    assert data["step"] < 1e-3  # sub-millimetre for a body of ~4 thigh units


def test_window_errors_are_the_protocols_positional_metric(view_inputs):
    """The error each window shows is the mean over frames of posecast's own positional metric."""
    store, (_, rnn) = view_inputs["store"], view_inputs["checkpoints"]
    data = page_json(view_inputs["page"].read_text())
    samples = protocol_samples(store, "amass-spl")
    skel = get_skeleton("smpl")
    forecaster = Forecaster.load(rnn)
    pred = forecaster.predict(torch.as_tensor(samples.seed), samples.target.shape[1]).double()
    target = expmap_to_rotmat(torch.as_tensor(samples.target[..., list(skel.major_joints), :], dtype=torch.float64))
    positional = per_frame_metrics(pred, target, skel)["positional"].mean(axis=1)  # (N,)
    shown = [w["errors"]["rnn"] for w in data["windows"]]
    np.testing.assert_allclose(shown, positional, rtol=1e-6)
    assert [w["action"] for w in data["windows"]] == ["test"] * 4 and [w["index"] for w in data["windows"]] == [
        0,
        1,
        2,
        3,
    ]
    assert (
        data["protocol"] == "amass-spl"
        and data["models"] == ["zero-velocity", "rnn"]
        and data["units"] == "thigh units"
    )


def test_zero_velocity_starts_at_the_last_seed_pose(view_inputs):
    view_set = collect_view(view_inputs["checkpoints"][:1], data=str(view_inputs["store"].path))
    window = view_set.windows[0]
    np.testing.assert_allclose(window.predictions["zero-velocity"][0], window.seed[-1], atol=1e-6)  # float32 model
    assert window.seed.shape == (120, 24, 3) and window.truth.shape == (60, 24, 3)


def test_page_is_self_contained(view_inputs):
    html = view_inputs["page"].read_text()
    assert "<script src" not in html and "<link" not in html  # nothing loaded from outside the file
    imports = json.loads(re.search(r'<script type="importmap">(.*?)</script>', html, re.S).group(1))["imports"]
    assert set(imports) == {"three", "three/addons/controls/OrbitControls.js"}
    assert all(url.startswith("data:text/javascript;base64,") for url in imports.values())
    three = base64.b64decode(imports["three"].split(",", 1)[1]).decode()
    assert "SPDX-License-Identifier: MIT" in three[:300]  # three.js travels with its licence header
    assert not re.search(r"""(?:src|href)=["']https?://""", html)


def test_two_predictions_files_are_two_models_of_the_same_windows(tmp_path, predictions_maker):
    a = predictions_maker(tmp_path / "model-a.npz", rng_seed=1)
    b = predictions_maker(tmp_path / "model-b.npz", rng_seed=2)
    data = page_data(collect_view([a, b], skeleton="smpl", protocol="amass-spl"))
    assert data["models"] == ["model-a", "model-b"] and data["fps"] == 60.0
    assert [(w["action"], w["index"]) for w in data["windows"]] == [("walking", 0), ("walking", 1), ("eating", 0)]
    assert all(w["seed_frames"] == 5 and w["frames"] == 7 for w in data["windows"])
    assert data["windows"][0]["errors"]["model-a"] != data["windows"][0]["errors"]["model-b"]


def test_motion_file_is_one_window_of_ground_truth(tmp_path):
    skel = get_skeleton("h36m")
    expmap = np.random.default_rng(2).normal(scale=0.2, size=(30, skel.num_joints, 3))
    bvh = write_bvh(tmp_path / "walk.bvh", expmap, skeleton=skel, fps=25)
    data = page_data(collect_view([bvh]))
    assert data["models"] == [] and data["fps"] == 25.0 and data["protocol"] is None
    assert [(w["action"], w["seed_frames"], w["frames"]) for w in data["windows"]] == [("walk", 0, 30)]


def test_windows_are_spread_over_the_set():
    np.testing.assert_array_equal(pick_windows(10, 3), [0, 4, 9])
    np.testing.assert_array_equal(pick_windows(3, 256), [0, 1, 2])


def test_cli_writes_the_page(tmp_path, view_inputs, capsys):
    out = tmp_path / "v.html"
    argv = [
        "view",
        *map(str, view_inputs["checkpoints"]),
        "--data",
        str(view_inputs["store"].path),
        "--windows",
        "2",
        "--out",
        str(out),
    ]
    assert main(argv) == 0
    data = page_json(out.read_text())
    assert len(data["windows"]) == 2 and data["note"] == "2 of the 4 windows" and data["protocol"] == "amass-spl"
    assert f"wrote {out}" in capsys.readouterr().out


def test_cli_baselines_beside_checkpoints_or_alone(tmp_path, view_inputs):
    store = str(view_inputs["store"].path)
    out = tmp_path / "v.html"
    assert (
        main(
            [
                "view",
                str(view_inputs["checkpoints"][1]),
                "--baseline",
                "zero-velocity",
                "--baseline",
                "constant-velocity",
                "--data",
                store,
                "--out",
                str(out),
            ]
        )
        == 0
    )
    data = page_json(out.read_text())
    assert data["models"] == ["rnn", "zero-velocity", "constant-velocity"]
    zero = [w["errors"]["zero-velocity"] for w in data["windows"]]
    ours = page_json(view_inputs["page"].read_text())  # the zero-velocity checkpoint: the same predictions
    np.testing.assert_allclose(zero, [w["errors"]["zero-velocity"] for w in ours["windows"]], rtol=1e-5)
    assert (
        main(["view", "--baseline", "zero-velocity", "--data", store, "--protocol", "amass-spl", "--out", str(out)])
        == 0
    )
    assert page_json(out.read_text())["models"] == ["zero-velocity"]


def _nan_predictions(tmp_path, maker):
    path = maker(tmp_path / "p.npz")
    arrays = dict(np.load(path))
    arrays["pred"][0, 0, 0] = np.nan
    np.savez(path, **arrays)
    return path


def _view(*args, out="v.html"):
    """argv of ``posecast view`` with ``--out`` in the test's folder (given as ``t``)."""
    return lambda t: ["view", *(a(t) if callable(a) else a for a in args), "--out", str(t / out)]


BAD = [
    # (what, argv builder (tmp_path, view_inputs, predictions maker), message part)
    ("missing source", lambda t, v, m: _view(str(t / "none.npz"))(t), "no such file"),
    ("predictions without skeleton", lambda t, v, m: _view(str(m(t / "p.npz")))(t), "needs --skeleton"),
    ("NaN predictions", lambda t, v, m: _view(str(_nan_predictions(t, m)), "--skeleton", "smpl")(t), "NaN"),
    ("checkpoint without data", lambda t, v, m: _view(str(v["checkpoints"][0]))(t), "--data"),
    ("out not html", lambda t, v, m: _view(str(m(t / "p.npz")), "--skeleton", "smpl", out="v.png")(t), ".html"),
    (
        "out under a file",
        lambda t, v, m: _view(str(m(t / "p.npz")), "--skeleton", "smpl", out="q.npz/v.html")(m(t / "q.npz").parent),
        "cannot write",
    ),
    (
        "zero windows",
        lambda t, v, m: _view(str(m(t / "p.npz")), "--skeleton", "smpl", "--windows", "0")(t),
        "--windows",
    ),
    ("mixed sources", lambda t, v, m: _view(str(v["checkpoints"][0]), str(m(t / "p.npz")))(t), "not both"),
    (
        "other targets",
        lambda t, v, m: _view(str(m(t / "a.npz")), str(m(t / "b.npz", target_seed=5)), "--skeleton", "smpl")(t),
        "another target",
    ),
    (
        "unknown protocol",
        lambda t, v, m: _view(str(v["checkpoints"][0]), "--data", str(v["store"].path), "--protocol", "nope")(t),
        "unknown protocol",
    ),
    (
        "baseline with files",
        lambda t, v, m: _view(str(m(t / "p.npz")), "--skeleton", "smpl", "--baseline", "zero-velocity")(t),
        "--baseline",
    ),
    (
        "baseline without protocol",
        lambda t, v, m: _view("--baseline", "zero-velocity", "--data", str(v["store"].path))(t),
        "--protocol",
    ),
    ("negative fps", lambda t, v, m: _view(str(m(t / "p.npz")), "--skeleton", "smpl", "--fps", "-5")(t), "--fps"),
    ("infinite fps", lambda t, v, m: _view(str(m(t / "p.npz")), "--skeleton", "smpl", "--fps", "inf")(t), "--fps"),
    (
        "busy port",
        lambda t, v, m: _view(str(m(t / "p.npz")), "--skeleton", "smpl", "--serve", "--port", str(_busy_port()))(t),
        "choose another --port",
    ),
    (
        "port without serve",
        lambda t, v, m: _view(str(m(t / "p.npz")), "--skeleton", "smpl", "--port", "8000")(t),
        "--serve",
    ),
    ("port out of range", lambda t, v, m: _view(str(m(t / "p.npz")), "--serve", "--port", "70000")(t), "0..65535"),
    ("pickled motion file", lambda t, v, m: _view(str(_pickled_motion(t)))(t), "pickled Python objects"),
    ("nothing to view", lambda t, v, m: _view()(t), "at least one SOURCE"),
    ("predictions without target", lambda t, v, m: _view(str(_no_target(t)), "--skeleton", "smpl")(t), "target"),
    # positions files: read as `score` reads them, so refused as it refuses them
    *[
        (f"positions {kind}", lambda t, v, m, k=kind: _view(str(_positions(t, k)), "--skeleton", "h36m")(t), message)
        for kind, message in {
            "in metres": "metres",
            "NaN": "NaN",
            "other frames": "differ in windows or frames",
        }.items()
    ],
    (
        "rotations with a 3D protocol",
        lambda t, v, m: _view(str(_positions(t, "rotations")), "--protocol", "h36m-3d-256")(t),
        "positions",
    ),
]


def _positions(tmp_path, kind):
    """An H3.6M positions file in mm (N, T, 32, 3), damaged as ``kind`` says."""
    rng = np.random.default_rng(0)
    target = rng.normal(0, 300, (2, 5, 32, 3))
    pred = target + rng.normal(0, 10, target.shape)
    if kind == "in metres":
        pred, target = pred / 1000, target / 1000
    elif kind == "NaN":
        pred[0, 0, 0, 0] = np.nan
    elif kind == "other frames":
        pred = pred[:, :3]
    elif kind == "rotations":  # rotation matrices of the 21 major joints (189 values a frame)
        pred = target = np.tile(np.eye(3).ravel(), (2, 5, 21))
    path = tmp_path / "pos.npz"
    np.savez(path, pred=pred, target=target)
    return path


_HELD = []  # sockets that keep their ports busy for the test session


def _busy_port() -> int:
    held = socket.socket()
    held.bind(("127.0.0.1", 0))
    held.listen()
    _HELD.append(held)
    return held.getsockname()[1]


def _pickled_motion(tmp_path):
    """An AMASS-layout motion file whose ``poses`` is a pickled object array."""
    path = tmp_path / "walk_poses.npz"
    np.savez(path, poses=np.array([np.zeros(156), None], dtype=object), mocap_framerate=np.array(60.0))
    return path


def _no_target(tmp_path):
    path = tmp_path / "nt.npz"
    np.savez(path, pred=np.tile(np.eye(3).ravel(), (1, 4, 15)))
    return path


@pytest.mark.parametrize("what, argv, message", BAD, ids=[b[0] for b in BAD])
def test_bad_input_exits_2_with_one_line(tmp_path, view_inputs, predictions_maker, capsys, what, argv, message):
    args = argv(tmp_path, view_inputs, predictions_maker)
    out = tmp_path / "v.html"
    out.write_text("old page")
    assert main(args) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and message in err, err
    assert out.read_text() == "old page"  # an existing output is never destroyed


def test_bad_view_set_is_refused(tmp_path):
    skel = get_skeleton("smpl")
    truth = np.zeros((3, 24, 3))
    bad = ViewSet(skel, 60.0, [ViewWindow("a", 0, truth[:1], truth, {"m": truth[:2]})], ("m",))
    with pytest.raises(InputError, match="lacks a prediction"):
        build_page(bad)
    with pytest.raises(InputError, match="no windows"):
        build_page(ViewSet(skel, 60.0, [], ()))


def test_serve_gives_the_page_on_localhost(tmp_path):
    skel = get_skeleton("smpl")
    truth = np.zeros((3, 24, 3))
    page = write_view(tmp_path / "v.html", ViewSet(skel, 60.0, [ViewWindow("a", 0, truth[:0], truth)], ()))
    server = serve_view(page, open_browser=False)
    try:
        url = f"http://127.0.0.1:{server.server_address[1]}/v.html"
        with urllib.request.urlopen(url, timeout=10) as response:
            assert response.read() == page.read_bytes()
        (tmp_path / "secret.txt").write_text("not for the browser")
        with pytest.raises(urllib.error.HTTPError, match="404"):
            urllib.request.urlopen(url.replace("v.html", "secret.txt"), timeout=10)
    finally:
        server.shutdown()
        server.server_close()


@pytest.mark.data
def test_h36m_page_of_256_windows_and_3_models_is_small(tmp_path, h36m_dir):
    """A page stays small: 256 H3.6M windows × 3 models under ~20 MB; MPJPE windows in mm as scored."""
    import warnings

    from posecast.evaluation.runner import baseline_forecaster, evaluate_samples
    from posecast.evaluation.viewer import forecasters_view_set

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # actions whose files the shared copy lacks
        samples = protocol_samples(h36m_dir, "h36m-3d-256")
    skel = samples.scoring_skeleton()
    models = {
        name: baseline_forecaster(name, skeleton=skel, protocol="h36m-3d-256")
        for name in ("zero-velocity", "constant-velocity")
    }
    models["zero-velocity-2"] = models["zero-velocity"]
    view_set = forecasters_view_set(models, samples, data=str(h36m_dir), windows=256)
    page = write_view(tmp_path / "h36m.html", view_set)
    size = page.stat().st_size
    print(f"h36m-3d-256, {len(view_set.windows)} windows x 3 models: {size / 1e6:.1f} MB")
    assert len(view_set.windows) == 256 and size < 20e6
    data = page_json(page.read_text())
    assert data["units"] == "mm" and data["metric"].startswith("MPJPE")
    # the mean of the window errors is the protocol's MPJPE of the predicted joints on the same windows
    pick = pick_windows(len(samples.seed), 256)
    shown_windows = dataclasses.replace(
        samples, seed=samples.seed[pick], target=samples.target[pick], actions=samples.actions[pick]
    )
    result = evaluate_samples(models["zero-velocity"], shown_windows)
    shown = np.mean([w["errors"]["zero-velocity"] for w in data["windows"]])
    np.testing.assert_allclose(shown, np.mean(result["per_frame"][f"mpjpe{len(skel.position_joints)}"]), rtol=1e-6)


@pytest.mark.slow  # a demo run of one step (~20 s on a busy machine); test_demo.py's own tiny demo covers the rest
def test_demo_report_has_the_view(tmp_path):
    from posecast.demo import run_demo

    result = run_demo(tmp_path / "demo", steps=1, num_sequences=10, echo=lambda line: None)
    data = page_json((result.out / "report" / "view.html").read_text())
    assert data["models"] == ["RNN-SPL", "RNN", "zero-velocity"] and len(data["windows"]) == result.num_test_windows
    assert "(view.html)" in result.report.read_text()
