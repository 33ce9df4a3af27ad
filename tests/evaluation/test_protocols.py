"""The protocol registry, the windows of every protocol, MPJPE and the 3D scoring JSON."""

from __future__ import annotations

import json
import warnings

import numpy as np
import pytest
import torch

from posecast.cli import main
from posecast.data.formats.cmu import read_cmu
from posecast.data.formats.h36m import read_h36m
from posecast.errors import InputError
from posecast.evaluation import get_protocol, list_protocols, register_protocol, score
from posecast.evaluation.protocols import PROTOCOLS, Protocol
from posecast.evaluation.resolve import family_of
from posecast.evaluation.runner import baseline_forecaster, evaluate_samples
from posecast.evaluation.samples import protocol_samples
from posecast.metrics import mpjpe
from posecast.models import list_baselines
from posecast.rotations import expmap_to_rotmat
from posecast.skeleton import get_skeleton

# one small data source per dataset of the registry (synthetic stands in for AMASS; BVH has its own tests)
DATA = {
    "h36m": "small_h36m_store",
    "cmu": "small_cmu_store",
    "amass": "synthetic",
    "amass-3d": "small_amass3d_store",
    "3dpw": "small_3dpw_store",
    "humaneva": "small_humaneva_store",
    "h36m-positions": "small_h36m_positions_store",
}


def _samples(request, name: str, **kwargs):
    proto = get_protocol(name)
    data = DATA[proto.dataset]
    data = data if data == "synthetic" else request.getfixturevalue(data)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the small folders hold 2 of 15 (8) actions
        return protocol_samples(data, name, **kwargs)


@pytest.mark.parametrize("name", [p for p in list_protocols() if get_protocol(p).dataset != "bvh"])
def test_every_protocol_cuts_its_windows_and_scores_zero_velocity(request, name):
    proto = get_protocol(name)
    samples = _samples(request, name)
    assert samples.seed.shape[1] == proto.seed_frames and samples.target.shape[1] == proto.target_frames
    result = evaluate_samples(
        baseline_forecaster("zero-velocity", skeleton=samples.scoring_skeleton(), protocol=name), samples
    )
    assert result["protocol"] == name and result["fps"] == proto.fps and result["n_samples"] == len(samples.seed)
    curve = result["per_frame"][next(iter(family_of(proto).curves))]  # the family's headline error
    assert len(curve) == proto.target_frames and curve[-1] > curve[0] > 0  # errors grow with the horizon
    if proto.sampler != "amass":  # validation: the protocol's own windows of its validation split
        validation = _samples(request, name, split="validation")
        assert validation.target.shape[1] == proto.target_frames and len(validation.seed) > 0


def test_registry_refuses_a_duplicate_and_names_the_choices():
    with pytest.raises(ValueError, match="already registered"):
        register_protocol(PROTOCOLS["h36m-srnn"])
    with pytest.raises(InputError, match="h36m-3d-256"):
        get_protocol("h36m-3d")
    with pytest.raises(ValueError, match="metric='angles'"):
        register_protocol(
            Protocol(
                name="x",
                description="",
                dataset="h36m",
                skeleton="h36m",
                fps=25.0,
                sampler="srnn",
                seed_frames=50,
                target_frames=25,
                metric="angles",
                layout="mpjpe",
                validation="mpjpe_mean",
            )
        )


def test_a_new_protocol_is_one_entry(request):
    """A protocol made of existing parts (here: h36m-3d-256's windows with 25 input frames) needs nothing else."""
    import dataclasses

    entry = dataclasses.replace(PROTOCOLS["h36m-3d-256"], name="h36m-3d-25in", seed_frames=25)
    register_protocol(entry)
    try:
        samples = _samples(request, "h36m-3d-25in")
        reference = _samples(request, "h36m-3d-256")
        np.testing.assert_array_equal(samples.seed, reference.seed[:, -25:])
        np.testing.assert_array_equal(samples.target, reference.target)
        assert (
            main(
                [
                    "baseline",
                    "zero-velocity",
                    "--protocol",
                    "h36m-3d-25in",
                    "--data",
                    str(request.getfixturevalue("small_h36m_store")),
                ]
            )
            == 0
        )
    finally:
        del PROTOCOLS["h36m-3d-25in"]


def _srnn_starts(t1: int, t2: int, rounds: int) -> list[tuple[int, int]]:
    # docs/protocols/rotation.md#h36m-srnn written out: a fresh RandomState per action, randint(16, T − 150)
    # alternating subactions.
    rng = np.random.RandomState(1234567890)
    out = []
    for _ in range(rounds):
        out.append((1, rng.randint(16, t1 - 150)))
        out.append((2, rng.randint(16, t2 - 150)))
    return out


@pytest.mark.parametrize("name, rounds, inputs", [("h36m-3d-256", 128, 50), ("h36m-3d-8", 4, 10)])
def test_h36m_3d_windows_by_hand(request, small_h36m, name, rounds, inputs):
    samples = _samples(request, name)
    assert list(dict.fromkeys(samples.actions)) == ["walking", "eating"]  # H3.6M's action order, the rest absent
    walking = {sub: read_h36m(small_h36m / "S5" / f"walking_{sub}.txt").expmap for sub in (1, 2)}
    draws = _srnn_starts(len(walking[1]), len(walking[2]), rounds)
    assert samples.seed.shape[0] == 2 * (2 * rounds)
    for n, (sub, i) in enumerate(draws[:: 37 if rounds > 4 else 1]):  # a spread of windows
        k = n * (37 if rounds > 4 else 1)
        # protocol: docs/protocols/mpjpe.md#h36m-3d-256-and-h36m-3d-8 — the target is always frames i + 50 … i + 74;
        # the input the I frames before.
        np.testing.assert_array_equal(samples.target[k], walking[sub][i + 50 : i + 75])
        np.testing.assert_array_equal(samples.seed[k], walking[sub][i + 50 - inputs : i + 50])


def test_h36m_3d_8_has_the_target_frames_of_srnn_and_256_the_windows_of_h36m_256(request):
    np.testing.assert_array_equal(_samples(request, "h36m-3d-8").target, _samples(request, "h36m-srnn").target)
    np.testing.assert_array_equal(_samples(request, "h36m-3d-256").seed, _samples(request, "h36m-256").seed)


def test_h36m_3d_splits_by_subject(request, small_h36m):
    validation = _samples(request, "h36m-3d-256", split="validation")
    s11 = read_h36m(small_h36m / "S11" / "walking_1.txt").expmap
    (_, i), *_ = _srnn_starts(len(s11), len(read_h36m(small_h36m / "S11" / "walking_2.txt").expmap), 4)
    np.testing.assert_array_equal(validation.target[0], s11[i + 50 : i + 75])  # subject 11, 8 windows an action
    assert len(validation.seed) == 2 * 8


@pytest.mark.parametrize("name, inputs", [("cmu-euler-8", 50), ("cmu-3d-8", 10)])
def test_cmu_windows_by_hand(request, small_cmu, name, inputs):
    samples = _samples(request, name)
    assert list(dict.fromkeys(samples.actions)) == ["running", "walking"]
    walking = read_cmu(
        small_cmu / "test" / "walking" / "walking_1.txt"
    ).expmap  # every 2nd frame (docs/datasets.md#cmu)
    rng = np.random.RandomState(1234567890)  # protocol: docs/protocols/rotation.md#cmu-euler-8 — fresh per test file
    starts = [rng.randint(0, len(walking) - 75) for _ in range(8)]
    for k, idx in enumerate(starts):
        np.testing.assert_array_equal(samples.target[8 + k], walking[idx + 50 : idx + 75])
        np.testing.assert_array_equal(samples.seed[8 + k], walking[idx + 50 - inputs : idx + 50])


def test_mpjpe_hand_solved():
    skel = get_skeleton("h36m")
    target = torch.zeros(1, 1, 32, 3, dtype=torch.float64)
    pred = torch.tensor([3.0, 4.0, 0.0], dtype=torch.float64).expand(1, 1, 22, 3)  # every predicted joint 5 mm off
    all_joints, predicted = mpjpe(pred, target, skel)
    # 22 predicted + 6 copied twins are 5 mm off; joints 0, 1, 6, 11 are exact: 28 · 5 / 32
    assert float(all_joints) == pytest.approx(28 * 5 / 32) and float(predicted) == pytest.approx(5.0)
    cmu = get_skeleton("cmu")
    all_joints, predicted = mpjpe(pred.new_full((1, 1, 25, 3), 2.0), torch.zeros(1, 1, 38, 3, dtype=torch.float64), cmu)
    # CMU: 25 predicted + 7 copied of 38, each √12 mm off
    assert float(all_joints) == pytest.approx(32 * 12**0.5 / 38) and float(predicted) == pytest.approx(12**0.5)


def test_zero_velocity_mpjpe_equals_a_hand_computation(request, small_h36m_store, fk_by_hand):
    samples = _samples(request, "h36m-3d-8")
    result = evaluate_samples(
        baseline_forecaster("zero-velocity", skeleton=get_skeleton("h36m"), protocol="h36m-3d-8"), samples
    )
    truth = np.stack([fk_by_hand(window, "h36m") for window in samples.target])  # (N, 25, 32, 3)
    last = np.stack([fk_by_hand(window[-1:], "h36m") for window in samples.seed])  # (N, 1, 32, 3)
    error = np.linalg.norm(truth - last, axis=-1)  # coinciding joints of a repeated frame are exact copies already
    walking = samples.actions == "walking"
    np.testing.assert_allclose(
        result["actions"]["walking"]["mpjpe"], error[walking].mean(-1).mean(0), rtol=1e-6
    )  # float32 features
    keep = list(get_skeleton("h36m").position_joints)
    np.testing.assert_allclose(
        result["actions"]["walking"]["mpjpe22"], error[walking][..., keep].mean(-1).mean(0), rtol=1e-6
    )
    np.testing.assert_allclose(
        result["average"]["mpjpe"], np.mean([result["actions"][a]["mpjpe"] for a in ("walking", "eating")], 0)
    )
    assert result["horizons_ms"] == [80, 160, 320, 400, 560, 720, 880, 1000]
    assert result["at_ms"]["400"]["mpjpe"] == pytest.approx(result["average"]["mpjpe"][9])


def test_score_3d_json_shapes_units_and_bad_input(tmp_path, capsys):
    rng = np.random.default_rng(0)
    target = rng.normal(0, 300, size=(4, 25, 32, 3))
    pred = target + rng.normal(0, 10, size=target.shape)
    actions = np.array(["walking", "walking", "eating", "eating"])
    keep = list(get_skeleton("h36m").position_joints)
    results = [
        score(p, t, protocol="h36m-3d-256", actions=actions)
        for p, t in (
            (pred, target),
            (pred[:, :, keep], target),
            (pred.reshape(4, 25, 96), target.reshape(4, 25, 96)),
            (pred[:, :, keep].reshape(4, 25, 66), target),
        )
    ]
    for other in results[1:]:
        assert other["actions"] == results[0]["actions"]  # the unpredicted joints come from the truth either way
    result = results[0]
    assert {"per_frame", "actions", "average", "horizons_ms", "at_ms", "unit"} <= set(result)
    assert set(result["per_frame"]) == {"mpjpe", "mpjpe22"} and set(result["actions"]) == {"walking", "eating"}
    np.savez(tmp_path / "p.npz", pred=pred, target=target, actions=actions)
    assert (
        main(
            [
                "score",
                "--protocol",
                "h36m-3d-256",
                "--pred",
                str(tmp_path / "p.npz"),
                "--json",
                str(tmp_path / "o.json"),
            ]
        )
        == 0
    )
    assert "average" in capsys.readouterr().out and json.loads((tmp_path / "o.json").read_text())["unit"] == "mm"
    bad = {
        "metres": (pred / 1000, target / 1000, "it looks like metres"),
        "nan": (np.where(pred > 500, np.nan, pred), target, "NaN"),
        "joints": (pred[:, :, :20], target, "shape"),
        "frames": (pred[:, :24], target, "differ"),
    }
    for name, (p, t, message) in bad.items():
        np.savez(tmp_path / f"{name}.npz", pred=p, target=t)
        assert main(["score", "--protocol", "h36m-3d-256", "--pred", str(tmp_path / f"{name}.npz")]) == 2, name
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and message in err[0] and f"{name}.npz" in err[0], (name, err)


def test_constant_velocity_continues_positions_and_rotations(request):
    skel = get_skeleton("h36m")
    xyz = baseline_forecaster("constant-velocity", skeleton=skel, protocol="h36m-3d-8")
    samples = _samples(request, "h36m-3d-8")
    seed = torch.from_numpy(samples.seed[:3])
    seen = xyz.predict_positions(seed, 1, joints="predicted")  # a one-frame horizon: p_T + (p_T − p_{T−1})
    positions = skel.positions_mm(expmap_to_rotmat(seed[:, -2:].double()))[..., list(skel.position_joints), :]
    torch.testing.assert_close(seen[:, 0].double(), 2 * positions[:, 1] - positions[:, 0], atol=1e-3, rtol=0)
    future = xyz.predict_positions(seed, 5)
    steps = future.diff(dim=1)
    torch.testing.assert_close(steps, steps[:, :1].expand_as(steps), atol=1e-3, rtol=0)  # one displacement
    rot = baseline_forecaster("constant-velocity", skeleton=skel, protocol="h36m-srnn").predict(seed, 4).double()
    delta = rot[:, :-1].transpose(-1, -2) @ rot[:, 1:]
    torch.testing.assert_close(delta, delta[:, :1].expand_as(delta), atol=1e-5, rtol=0)  # one relative rotation


@pytest.mark.parametrize("protocol", [p for p in list_protocols() if get_protocol(p).dataset in DATA])
def test_baseline_cli_for_every_protocol(protocol, request, tmp_path):
    data = DATA[get_protocol(protocol).dataset]
    data = data if data == "synthetic" else str(request.getfixturevalue(data))
    for name in list_baselines():
        out = tmp_path / f"{protocol}-{name}.json"
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # the small folders hold 2 of 15 (8) actions
            assert main(["baseline", name, "--protocol", protocol, "--data", data, "--json", str(out)]) == 0
        result = json.loads(out.read_text())
        assert result["protocol"] == protocol and result["n_samples"] > 0


def test_baseline_cli_prints_each_metric_family_and_refuses_a_foreign_store(small_cmu_store, capsys):
    for protocol in ("cmu-3d-8", "cmu-euler-8"):  # a positions and a rotation protocol of the same data
        assert main(["baseline", "zero-velocity", "--protocol", protocol, "--data", str(small_cmu_store)]) == 0
    text = capsys.readouterr().out
    assert "MPJPE (mm, all 38 joints)" in text and "Euler error (rad)" in text
    assert main(["baseline", "zero-velocity", "--protocol", "h36m-3d-256", "--data", str(small_cmu_store)]) == 2
    assert "does not match protocol h36m-3d-256" in capsys.readouterr().err


def test_report_3d_layout_averages_seeds_per_action(tmp_path, capsys):
    from posecast.evaluation.report import comparison_table, group_runs, load_run

    rng = np.random.default_rng(1)
    target = rng.normal(0, 300, size=(4, 25, 32, 3))
    actions = np.array(["walking", "walking", "eating", "eating"])
    paths = []
    for seed, noise in enumerate((5.0, 7.0)):
        result = score(
            target + rng.normal(0, noise, size=target.shape), target, protocol="h36m-3d-256", actions=actions
        )
        path = tmp_path / f"seed{seed}.json"
        path.write_text(json.dumps({**result, "preset": "h36m3d/mine", "seed": seed}))
        paths.append((path, result))
    header, rows = comparison_table(group_runs([load_run(p) for p, _ in paths]), layout="3d")
    assert header == ["model", "action", "80", "160", "320", "400", "560", "720", "880", "1000"]
    assert [r[1] for r in rows] == ["walking", "eating", "average"]
    values = [paths[0][1]["actions"]["walking"]["mpjpe"][1], paths[1][1]["actions"]["walking"]["mpjpe"][1]]
    assert rows[0][2] == f"{np.mean(values):.1f} ± {np.std(values, ddof=1):.1f}"  # mean ± sample std over the seeds
    assert main(["report", *(str(p) for p, _ in paths), "--out", str(tmp_path / "report")]) == 0
    assert "average" in (tmp_path / "report" / "report.md").read_text()
    with pytest.raises(InputError, match="does not fit"):
        comparison_table(group_runs([load_run(p) for p, _ in paths]), layout="long")
