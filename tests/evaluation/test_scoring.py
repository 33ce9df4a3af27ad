import json

import numpy as np
import pytest
import roma
import torch

from posecast.cli import main
from posecast.errors import InputError
from posecast.evaluation import family_of, score
from posecast.evaluation.protocols import get_protocol, list_protocols
from posecast.evaluation.runner import baseline_forecaster, evaluate_samples, predict_samples
from posecast.evaluation.samples import protocol_samples
from posecast.rotations import expmap_to_rotmat


def _rotmat_predictions(n=6, t=60, noise=0.1, seed=0):
    gen = torch.Generator().manual_seed(seed)
    target = roma.random_rotmat((n, t, 15), dtype=torch.float64)
    offset = roma.rotvec_to_rotmat(noise * torch.randn(n, t, 15, 3, generator=gen, dtype=torch.float64))
    return (target @ offset).flatten(-3).numpy(), target.flatten(-3).numpy()


def test_json_shape_amass():
    pred, target = _rotmat_predictions()
    result = score(pred, target, protocol="amass-spl", skeleton="smpl", rep="rotmat")
    assert set(result) == {"protocol", "n_samples", "fps", "per_frame", "until"}
    assert result["n_samples"] == 6
    assert set(result["per_frame"]) == {"euler", "joint_angle", "positional", "pck"}
    assert list(result["per_frame"]["pck"]) == ["0.001", "0.005", "0.01", "0.02", "0.05", "0.1", "0.15", "0.2", "0.3"]
    assert list(result["until"]) == ["3", "6", "12", "18", "24", "36", "48", "60"]
    assert set(result["until"]["60"]) == {"euler", "joint_angle", "positional", "auc"}
    json.dumps(result)  # plain JSON types only


def test_until_sums_per_frame_and_short_term_uses_24_frame_mask():
    pred, target = _rotmat_predictions()
    long = score(pred, target, protocol="amass-spl", skeleton="smpl", rep="rotmat")
    short = score(pred[:, :24], target[:, :24], protocol="amass-spl", skeleton="smpl", rep="rotmat")
    for h in ("3", "12", "24"):
        assert long["until"][h] == pytest.approx(short["until"][h])
    assert long["until"]["60"]["joint_angle"] == pytest.approx(sum(long["per_frame"]["joint_angle"]))
    assert long["until"]["36"]["euler"] == pytest.approx(sum(long["per_frame"]["euler"][:36]))


def test_representations_agree():
    pred, target = _rotmat_predictions(n=3, t=6)
    ref = score(pred, target, protocol="amass-spl", skeleton="smpl", rep="rotmat")
    for rep, fn in (("quat", roma.rotmat_to_unitquat), ("expmap", roma.rotmat_to_rotvec)):

        def conv(x, fn=fn, rep=rep):
            out = fn(torch.from_numpy(x).unflatten(-1, (15, 3, 3)))
            return (roma.quat_xyzw_to_wxyz(out) if rep == "quat" else out).flatten(-2).numpy()

        other = score(conv(pred), conv(target), protocol="amass-spl", skeleton="smpl", rep=rep)
        assert other["until"]["6"] == pytest.approx(ref["until"]["6"], rel=1e-6)


def test_bad_inputs_raise_input_error():
    pred, target = _rotmat_predictions(n=2, t=4)
    with pytest.raises(InputError, match="differ in shape"):
        score(pred[:, :3], target, protocol="amass-spl", rep="rotmat")
    bad = pred.copy()
    bad[0, 0, 0] = np.nan
    with pytest.raises(InputError, match="NaN"):
        score(bad, target, protocol="amass-spl", rep="rotmat")
    with pytest.raises(InputError, match="values a frame"):
        score(pred[..., :100], target[..., :100], protocol="amass-spl", rep="rotmat")
    with pytest.raises(InputError, match="unknown protocol"):
        score(pred, target, protocol="amass", rep="rotmat")
    with pytest.raises(InputError, match="unknown representation"):
        score(pred, target, protocol="amass-spl", rep="euler")
    with pytest.raises(InputError, match="unknown skeleton"):
        score(pred, target, protocol="amass-spl", skeleton="kinect", rep="rotmat")
    with pytest.raises(InputError, match="not made of rotation"):
        score(pred, 2 * target, protocol="amass-spl", rep="rotmat")


def _run_cli(args, capsys):
    code = main(args)
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def test_score_cli_and_errors(tmp_path, capsys):
    pred, target = _rotmat_predictions(n=2, t=24)
    good = tmp_path / "pred.npz"
    np.savez(good, pred=pred, target=target)
    out = tmp_path / "out" / "score.json"
    code, stdout, _ = _run_cli(["score", "--protocol", "amass-spl", "--pred", str(good), "--json", str(out)], capsys)
    assert code == 0 and "PCK (AUC)" in stdout
    assert json.loads(out.read_text())["n_samples"] == 2

    np.savez(tmp_path / "nokey.npz", pred=pred)
    cases = {
        str(tmp_path / "missing.npz"): "no such file",
        str(tmp_path / "nokey.npz"): "missing array(s) target",
    }
    for path, message in cases.items():
        code, _, stderr = _run_cli(["score", "--protocol", "amass-spl", "--pred", path], capsys)
        assert code == 2 and message in stderr and path in stderr
        assert len(stderr.strip().splitlines()) == 1 and "Traceback" not in stderr
    code, _, stderr = _run_cli(["score", "--protocol", "amass-spl", "--pred", str(good), "--rep", "quat"], capsys)
    assert code == 2 and "values a frame" in stderr


def test_existing_json_is_not_damaged_by_a_failed_run(tmp_path, capsys):
    out = tmp_path / "score.json"
    out.write_text('{"kept": true}')
    code, _, _ = _run_cli(
        ["score", "--protocol", "amass-spl", "--pred", str(tmp_path / "none.npz"), "--json", str(out)], capsys
    )
    assert code == 2 and json.loads(out.read_text()) == {"kept": True}


def test_zero_velocity_on_a_synthetic_store(tmp_path):
    from posecast.data.synthetic import write_synthetic_store

    store = write_synthetic_store(tmp_path / "store", 8, seed=1, length=420)
    samples = protocol_samples(store, "amass-spl")
    # 420-frame test sequences give windows at 0, 120, 240 (stride 120, length 180)
    n_test = len(store.sequences("test"))
    assert samples.seed.shape == (3 * n_test, 120, 24, 3) and samples.target.shape[1] == 60
    result = evaluate_samples(
        baseline_forecaster("zero-velocity", skeleton=samples.scoring_skeleton(), protocol="amass-spl"), samples
    )
    per_frame = np.asarray(result["per_frame"]["joint_angle"])
    assert per_frame[0] > 0 and per_frame[-1] > per_frame[0]  # errors grow with the horizon


def test_h36m_euler_projects_predictions_first():
    # rotation-matrix predictions slightly off SO(3) (as a network writes them): |R[0,2]| may
    # exceed 1, which gives NaN Euler angles unless the prediction is projected (docs/protocols/rotation.md#the-metrics)
    gen = torch.Generator().manual_seed(5)
    target = roma.random_rotmat((8, 25, 21), dtype=torch.float64)
    pred = target @ roma.rotvec_to_rotmat(0.05 * torch.randn(8, 25, 21, 3, generator=gen, dtype=torch.float64))
    pred = pred * 1.01
    pred[0, 0, 1] = torch.tensor([[0.0, 0.0, 1.02], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]], dtype=torch.float64)
    result = score(pred.flatten(-3).numpy(), target.flatten(-3).numpy(), protocol="h36m-srnn", rep="rotmat")
    assert np.isfinite(result["srnn_euler"]["all"]).all()
    exact = score((pred / 1.01).flatten(-3).numpy(), target.flatten(-3).numpy(), protocol="h36m-srnn", rep="rotmat")
    np.testing.assert_allclose(result["srnn_euler"]["all"][1:], exact["srnn_euler"]["all"][1:], rtol=1e-3)


def test_api_train_then_evaluate(tmp_path):
    import posecast.api as pc
    from posecast.data.synthetic import write_synthetic_store

    write_synthetic_store(tmp_path / "store", 6, seed=2, length=400)
    fit = pc.train(
        "synthetic/rnn-spl",
        ["train.max_steps=3", "train.validate_every=3"],
        data=tmp_path / "store",
        out=tmp_path / "run",
    )
    assert fit.step == 3 and (tmp_path / "run" / "checkpoints" / "best.pt").is_file()
    result = pc.evaluate(tmp_path / "run", protocol="amass-spl", data=tmp_path / "store")
    assert result["protocol"] == "amass-spl" and np.isfinite(result["until"]["60"]["joint_angle"])


@pytest.fixture(scope="module")
def stores(request, tmp_path_factory):
    """A small store per dataset a protocol reads, built on first use."""
    from posecast.data.synthetic import write_synthetic_store

    return {
        "h36m": lambda: request.getfixturevalue("small_h36m_store"),
        "cmu": lambda: request.getfixturevalue("small_cmu_store"),
        "amass": lambda: write_synthetic_store(tmp_path_factory.mktemp("amass") / "store", 8, seed=1, length=420).path,
        "humaneva": lambda: request.getfixturevalue("small_humaneva_store"),
        "h36m-positions": lambda: request.getfixturevalue("small_h36m_positions_store"),
    }


@pytest.mark.parametrize("name", list_protocols())
def test_a_predictions_file_scores_as_evaluate(name, stores):
    """``score`` of a model's predictions as a file holds them (positions of the P predicted joints flat,
    as siMLPe writes (N, T, 66); rotation matrices of the major joints) equals ``evaluate``."""
    proto = get_protocol(name)
    if proto.dataset not in stores:
        pytest.skip(f"no small {proto.dataset} store here; the layouts of {name} are in test_score_layouts.py")
    samples = protocol_samples(stores[proto.dataset](), proto)
    skel = samples.scoring_skeleton()
    forecaster = baseline_forecaster("constant-velocity", skeleton=skel, protocol=proto)
    expected = evaluate_samples(forecaster, samples)
    expected.pop("skipped_actions", None)
    pred = predict_samples(forecaster, samples)
    family = family_of(proto)
    if family.sampled:  # K futures of the scored joints in metres, as `posecast windows` gives the windows
        got = score(
            pred.numpy(),
            family.windows(samples.target, skel),
            protocol=name,
            actions=samples.actions,
            seed=family.windows(samples.seed, skel),
            subjects=samples.subjects,
            sequences=samples.sequences,
            starts=samples.starts,
        )
        assert got.pop("sampling_seed") is None and expected.pop("sampling_seed") == 0  # evaluate drew with seed 0
        assert _leaves(got) == _leaves(expected)  # the same numbers, bit for bit
        return
    target = expmap_to_rotmat(torch.from_numpy(samples.target).double())  # (N, T, J, 3, 3)
    if proto.metric == "mpjpe":
        rows = (pred.flatten(-2), skel.positions_mm(target))
        options = {}
    else:
        rows = (pred.flatten(-3), target[..., list(skel.major_joints), :, :].flatten(-3))
        seed = expmap_to_rotmat(torch.from_numpy(samples.seed).double()).flatten(-3)  # all joints, as evaluate
        options = {"rep": None, "seed": seed.numpy()}
    got = score(*(x.numpy() for x in rows), protocol=name, skeleton=skel, actions=samples.actions, **options)
    got, expected = _leaves(got), _leaves(expected)
    assert got.keys() == expected.keys()
    for where, value in got.items():
        assert value == pytest.approx(expected[where], abs=1e-9), where


def _leaves(result, path: str = "") -> dict:
    """A nested result → ``{path: value}`` of its leaves (lists whole)."""
    if isinstance(result, dict):
        return {k: v for key, value in result.items() for k, v in _leaves(value, f"{path}/{key}").items()}
    return {path: result}
