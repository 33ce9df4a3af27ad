"""The stochastic protocols end to end: DLow's windows and the multimodal sets against a hand computation, both
averaging rules through the command line, the HumanEva-I golden numbers, the windows → numpy → score round trip,
the prediction path (K futures, one seed, the same futures), validation's criterion and the viewer's futures."""

from __future__ import annotations

import hashlib
import json
import re
import warnings
from pathlib import Path

import numpy as np
import pytest
import torch
from torch.testing import assert_close

from posecast.cli import main
from posecast.data.normalization import Normalizer
from posecast.data.prepare import prepare
from posecast.errors import InputError
from posecast.evaluation import get_protocol, window_futures
from posecast.evaluation.family_stochastic import STOCHASTIC
from posecast.evaluation.report import comparison_table, group_runs, load_run, table_caption
from posecast.evaluation.runner import baseline_forecaster, evaluate_samples, predict_samples, score_samples
from posecast.evaluation.samples import protocol_samples
from posecast.evaluation.window_export import protocol_windows
from posecast.forecaster import Forecaster
from posecast.models import build_model, model_config
from posecast.training.validation import make_validator

HUMANEVA_SHA256 = "431785f422150cb685b63062121bc0b8696026c78811ba549bfbea8ddb346fc1"
SPEC_ZERO_VELOCITY = {  # docs/protocols/stochastic.md#reference-numbers: DLow's reference code on the staged file
    "all": (188, 0.565160, 0.749258, 0.620773, 0.754264),
    "skip-singletons": (183, 0.563439, 0.746820, 0.620572, 0.751962),
}


def _quiet(function, *args, **kwargs):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # small stores: not the benchmark's 188 windows
        return function(*args, **kwargs)


# ------------------------------------------------------------------------------- a store designed by hand


def _designed(files) -> dict:
    """A HumanEva-I-shaped file whose last observed poses make the multimodal sets {0, 2}, {1}, {3, 4}.

    Test windows (file order, starts every 15 frames below L − 75): Validate/S1 'Walking 1 chunk0' (105 frames:
    starts 0, 15), 'Gestures 1 chunk0' (75 frames: none, the bound is exclusive), Validate/S2 'Jog 1 chunk0' (91:
    0, 15) and 'Box 1 chunk0' (76: 0). Train/S1 'Walking 1 chunk0' (120: 0, 15, 30) gives the validation windows.
    """
    rng = np.random.default_rng(5)
    a, gestures, b, c = (files.motion(rng, n, 15) for n in (105, 75, 91, 76))
    q1, q2, q3 = (rng.normal(scale=0.3, size=(15, 3)).astype(np.float32) for _ in range(3))
    q2 += np.float32(2.0)  # far from every other pose: window 1 is a singleton

    def put(seq, frame, pose, shift):  # that frame's root-relative pose, wherever the root is
        seq[frame] = pose - pose[:1] + seq[frame, :1] + np.float32(shift) * (np.arange(15) > 0)[:, None]

    put(a, 14, q1, 0.0)  # window 0's last observed pose (frame s + 14)
    put(b, 14, q1, 0.02)  # window 2: 0.02 m off in every coordinate of 14 joints, √(14·3)·0.02 = 0.13 m
    put(a, 29, q2, 0.0)  # window 1
    put(b, 29, q3, 0.0)  # window 3
    put(c, 14, q3, 0.03)  # window 4: 0.19 m from window 3
    return {
        "Validate/S1": {"Walking 1 chunk0": a, "Gestures 1 chunk0": gestures},
        "Validate/S2": {"Jog 1 chunk0": b, "Box 1 chunk0": c},
        "Train/S1": {"Walking 1 chunk0": files.motion(rng, 120, 15)},
    }


@pytest.fixture(scope="module")
def designed(tmp_path_factory, positions_files):
    data = _designed(positions_files)
    raw = positions_files.write(tmp_path_factory.mktemp("designed") / "data_3d_humaneva15.npz", data)
    store = tmp_path_factory.mktemp("designed-store") / "store"
    prepare("humaneva", raw=raw, out=store, progress=False)
    return data, store


def _by_hand(data: dict):
    """DLow's rule written out: (subject, sequence, start) and the root-relative windows (N, 75, 42)."""
    keys, windows = [], []
    for subject in ("Validate/S1", "Validate/S2"):
        for name, seq in data[subject].items():
            rel = (seq[:, 1:] - seq[:, :1]).reshape(len(seq), 42)
            for start in range(0, len(seq) - 75, 15):
                keys.append((subject, name, start))
                windows.append(rel[start : start + 75])
    return keys, np.stack(windows)


def test_dlow_windows_and_multimodal_sets_are_the_hand_computation(designed):
    data, store = designed
    keys, windows = _by_hand(data)
    assert [k[2] for k in keys] == [0, 15, 0, 15, 0]  # 'Gestures 1 chunk0' (75 frames) has no window
    samples = _quiet(protocol_samples, store, "humaneva-dlow")
    assert list(zip(samples.subjects, samples.sequences, samples.starts.tolist())) == keys
    exported = _quiet(protocol_windows, store, "humaneva-dlow")  # root-relative metres of the 14 scored joints
    np.testing.assert_array_equal(exported.seed.reshape(5, 15, 42), windows[:, :15])
    np.testing.assert_array_equal(exported.target.reshape(5, 60, 42), windows[:, 15:])
    # the multimodal sets: pairwise distances of the last observed poses, float64, strictly below 0.5
    last = windows[:, 14].astype(np.float64)
    near = np.linalg.norm(last[:, None] - last[None], axis=-1) < 0.5
    offsets = np.concatenate([[0], np.cumsum(near.sum(1))])
    np.testing.assert_array_equal(exported.extra["multimodal_offsets"], offsets)
    np.testing.assert_array_equal(exported.extra["multimodal_indices"], np.nonzero(near)[1])
    assert [list(np.nonzero(row)[0]) for row in near] == [[0, 2], [1], [0, 2], [3, 4], [3, 4]]
    lines = "".join(f"{s},{q},{b}\n" for s, q, b in keys)
    assert str(exported.extra["windows_sha256"]) == hashlib.sha256(lines.encode()).hexdigest()
    # validation: DLow's windows of the training split (the benchmark has no validation split)
    validation = protocol_samples(store, "humaneva-dlow", split="validation")
    assert validation.starts.tolist() == [0, 15, 30] and set(validation.subjects) == {"Train/S1"}


def test_both_rules_through_the_command_line_on_a_set_with_a_singleton(designed, tmp_path, capsys):
    data, store = designed
    _, windows = _by_hand(data)
    out = tmp_path / "zero.json"
    argv = ["baseline", "zero-velocity", "--protocol", "humaneva-dlow", "--data", str(store), "--json", str(out)]
    assert _quiet(main, argv) == 0
    printed = capsys.readouterr().out
    assert re.search(r"^all +5 +1 ", printed, re.M) and re.search(r"^skip-singletons +4 +1 ", printed, re.M)
    result = json.loads(out.read_text())
    future = windows[:, 15:].astype(np.float64)  # (5, 60, 42)
    last = windows[:, 14].astype(np.float64)
    frame = np.linalg.norm(future - last[:, None], axis=-1)  # (5, 60): one future, the last pose held
    sets = [[0, 2], [1], [0, 2], [3, 4], [3, 4]]
    mm = np.linalg.norm(future[None] - last[:, None, None], axis=-1)  # (5 windows, 5 members' futures, 60)
    per_window = {
        "ade": frame.mean(1),
        "fde": frame[:, -1],
        "mmade": np.array([mm[i, members].mean(-1).mean() for i, members in enumerate(sets)]),
        "mmfde": np.array([mm[i, members, -1].mean() for i, members in enumerate(sets)]),
    }
    for rule, keep in (("all", [0, 1, 2, 3, 4]), ("skip-singletons", [0, 2, 3, 4])):
        values = result["rules"][rule]
        assert values["num_windows"] == len(keep) and values["apd"] == 0.0
        for name, by_hand in per_window.items():
            assert values[name] == pytest.approx(by_hand[keep].mean(), abs=1e-9), (rule, name)
    table = result["windows"]
    assert table["multimodal_size"] == [2, 1, 2, 2, 2] and table["index"] == [0, 1, 2, 3, 4]
    assert table["subject"][2:] == ["Validate/S2"] * 3 and table["start"] == [0, 15, 0, 15, 0]
    assert_close(torch.tensor(table["mmade"], dtype=torch.float64), torch.from_numpy(per_window["mmade"]))
    assert result["samples"] == 1 and result["unit"] == "m" and result["singletons"] == [1]
    assert "whole pose vector" in result["distance"]


def test_humaneva_zero_velocity_golden_numbers_through_the_command_line(humaneva_store, tmp_path, capsys):
    out = tmp_path / "zero.json"
    argv = [
        "baseline",
        "zero-velocity",
        "--protocol",
        "humaneva-dlow",
        "--data",
        str(humaneva_store),
        "--json",
        str(out),
    ]
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # the staged file's windows are the benchmark's: no warning
        assert main(argv) == 0
    printed = capsys.readouterr().out
    assert "0.5652  0.7493  0.6208  0.7543" in printed  # ADE FDE MMADE MMFDE, all windows
    result = json.loads(out.read_text())
    assert result["windows_sha256"] == HUMANEVA_SHA256 and result["singletons"] == [4, 64, 141, 164, 182]
    for rule, (count, *numbers) in SPEC_ZERO_VELOCITY.items():
        values = result["rules"][rule]
        assert values["num_windows"] == count and values["apd"] == 0
        got = [values[name] for name in ("ade", "fde", "mmade", "mmfde")]
        assert_close(
            torch.tensor(got, dtype=torch.float64), torch.tensor(numbers, dtype=torch.float64), atol=1e-6, rtol=0
        )
    assert result["per_frame"]["ade"][-1] > result["per_frame"]["ade"][0] > 0
    assert np.mean(result["per_frame"]["ade"]) == pytest.approx(result["rules"]["all"]["ade"], rel=1e-12)


@pytest.mark.parametrize("layout", ["scored joints", "every joint with the root"])
def test_windows_then_numpy_zero_velocity_scores_as_the_baseline(small_humaneva_store, tmp_path, layout):
    """The documented round trip (docs/scoring.md): windows → your model (here numpy's zero-velocity) →
    preds.npz with pred (N, K, T, J, 3) → score, equal to `posecast baseline zero-velocity` bit for bit."""
    store = str(small_humaneva_store)
    assert (
        _quiet(main, ["windows", "--protocol", "humaneva-dlow", "--data", store, "--out", str(tmp_path / "w.npz")]) == 0
    )
    w = dict(np.load(tmp_path / "w.npz"))
    assert w["seed"].shape == (12, 15, 14, 3) and w["target"].shape == (12, 60, 14, 3) and str(w["unit"]) == "m"
    pred = np.repeat(w["seed"][:, None, -1:], 60, axis=2)  # (N, K = 1, 60, 14, 3)
    if layout != "scored joints":  # all 15 joints, the root anywhere: score subtracts it
        root = np.full((*pred.shape[:3], 1, 3), 1.5, dtype=np.float32)
        pred = np.concatenate([root, pred + root], axis=3)
    keep = ("target", "seed", "actions", "subjects", "sequences", "starts", "fingerprint")
    np.savez(tmp_path / "preds.npz", pred=pred, **{k: w[k] for k in keep})
    base = ["baseline", "zero-velocity", "--protocol", "humaneva-dlow", "--data", store]
    assert _quiet(main, [*base, "--json", str(tmp_path / "b.json")]) == 0
    expected = json.loads((tmp_path / "b.json").read_text())
    for extra in ([], ["--data", store]):
        argv = ["score", "--protocol", "humaneva-dlow", "--pred", str(tmp_path / "preds.npz"), *extra]
        assert _quiet(main, [*argv, "--json", str(tmp_path / "s.json")]) == 0
        got = json.loads((tmp_path / "s.json").read_text())
        assert got["sampling_seed"] is None and got["windows"]["subject"] == expected["windows"]["subject"]
        if layout == "scored joints":  # the same float32 futures: the same numbers, bit for bit
            assert got["rules"] == expected["rules"] and got["windows"] == expected["windows"]
            assert got["per_frame"] == expected["per_frame"]
        else:  # (x + 1.5) − 1.5 in float32 is x to a few 1e-7 m
            for rule in ("all", "skip-singletons"):
                assert got["rules"][rule] == pytest.approx(expected["rules"][rule], abs=1e-6)
    # only pred and the targets: --data gives the observations (the multimodal sets) and the windows' names
    np.savez(tmp_path / "bare.npz", pred=pred, target=w["target"])
    argv = ["score", "--protocol", "humaneva-dlow", "--pred", str(tmp_path / "bare.npz"), "--data", store]
    assert _quiet(main, [*argv, "--json", str(tmp_path / "s.json")]) == 0
    names = ("subject", "sequence", "start", "multimodal_size")
    got = json.loads((tmp_path / "s.json").read_text())["windows"]
    assert {k: got[k] for k in names} == {k: expected["windows"][k] for k in names}


# ------------------------------------------------------------------------------- the prediction path


def test_k_futures_one_seed_the_same_futures_and_every_path_agrees(small_humaneva_store, tiny_stars):
    stars = tiny_stars()
    samples = _quiet(protocol_samples, small_humaneva_store, "humaneva-dlow")
    first, again = (evaluate_samples(stars, samples, seed=3) for _ in range(2))
    assert first == again and first["samples"] == 50 and first["sampling_seed"] == 3
    other = evaluate_samples(stars, samples, seed=4)
    assert other["rules"]["all"]["apd"] != first["rules"]["all"]["apd"]
    assert evaluate_samples(stars, samples, samples=7)["samples"] == 7
    # the held futures (validation, the viewer) score as the streamed ones of seed 0
    pred = predict_samples(stars, samples)
    assert pred.shape == (12, 50, 60, 14, 3)
    streamed = evaluate_samples(stars, samples)
    assert score_samples(pred, samples) == streamed
    # the viewer's futures: the same futures, the best of them by ADE as the result's
    futures = window_futures(
        {
            "stars": stars,
            "zero": baseline_forecaster("zero-velocity", skeleton=samples.skeleton, protocol="humaneva-dlow"),
        },
        samples,
    )
    assert futures.futures["stars"].shape == (12, 50, 60, 15, 3) and futures.futures["zero"].shape[1] == 1
    assert futures.observation.shape == (12, 15, 15, 3) and (futures.truth[..., 0, :] == 0).all()  # the root at 0
    assert futures.best["stars"].tolist() == streamed["windows"]["best_sample"]
    ade = torch.tensor(streamed["windows"]["ade"], dtype=torch.float64)
    assert_close(torch.from_numpy(futures.ade["stars"]), ade, rtol=0, atol=1e-12)
    drawn = futures.futures["stars"][np.arange(12), futures.best["stars"]][..., 1:, :]  # (12, 60, 14, 3)
    error = np.linalg.norm((drawn - futures.truth[..., 1:, :]).reshape(12, 60, 42), axis=-1).mean(-1).astype(np.float64)
    assert_close(torch.from_numpy(error), torch.from_numpy(futures.ade["stars"]), rtol=1e-6, atol=1e-7)
    some = window_futures({"stars": stars}, samples, windows=[3, 0], num_samples=5)
    assert some.windows.tolist() == [3, 0] and some.futures["stars"].shape == (2, 5, 60, 15, 3)
    assert some.sequences.tolist() == [samples.sequences[3], samples.sequences[0]]


def test_validation_scores_best_of_k_ade_of_the_training_windows(small_humaneva_store, tiny_stars):
    """The seam of training: make_validator → the protocol's validation windows (the training split's), K = 10,
    reduced by the family's criterion, the validation result's best-of-K ADE."""
    stars = tiny_stars()
    validator = make_validator(small_humaneva_store, protocol="humaneva-dlow")
    assert validator.samples.split == "validation" and set(validator.samples.subjects) == {"Train/S1"}
    score = validator(stars)
    result = evaluate_samples(stars, validator.samples)
    assert result["samples"] == get_protocol("humaneva-dlow").stochastic.validation_samples == 10
    assert score == pytest.approx(result["rules"]["all"]["ade"], rel=1e-12) and score == validator(stars)
    assert "best of k ade" in validator.metric


def test_validation_draws_no_more_futures_than_a_dlow_mapping_has(small_humaneva_store):
    """A DLow mapping trained for K = 3 latents validates on its 3 futures, not the protocol's 10; the test draws
    the protocol's 50 and a mapping of fewer latents is refused there, never silently scored on fewer."""
    options = {"nz": 4, "rnn": 8, "mlp": 8, "mlp_out": 6, "samples": 3, "map_mlp": 8, "map_mlp_out": 6}
    cfg = model_config(backbone="dlow", dlow={**options, "stage": "dlow"})
    torch.manual_seed(0)
    model = build_model(cfg, skeleton="humaneva15", rep="xyz").eval()
    dlow = Forecaster(model, model_config=cfg, skeleton="humaneva15", rep="xyz", normalizer=Normalizer.identity(42))
    assert model.max_samples == 3
    validator = make_validator(small_humaneva_store, protocol="humaneva-dlow")
    assert evaluate_samples(dlow, validator.samples)["samples"] == 3 and np.isfinite(validator(dlow))
    with pytest.raises(InputError, match="samples=3 futures, not 50"):
        evaluate_samples(dlow, _quiet(protocol_samples, small_humaneva_store, "humaneva-dlow"))


def test_options_of_k_futures_are_refused_where_they_do_not_belong(small_humaneva_store, small_h36m_store):
    samples = _quiet(protocol_samples, small_humaneva_store, "humaneva-dlow")
    zero = baseline_forecaster("zero-velocity", skeleton=samples.skeleton, protocol="humaneva-dlow")
    with pytest.raises(InputError, match="FID is defined on h36m-dlow only"):
        evaluate_samples(zero, samples, fid_classifier="x.pth")
    with pytest.raises(InputError, match="--fid-state and --fid-draws go with --fid-classifier"):
        evaluate_samples(zero, samples, fid_state="zeros")
    other = _quiet(protocol_samples, small_h36m_store, "h36m-3d-8")
    xyz = baseline_forecaster("zero-velocity", skeleton=other.skeleton, protocol="h36m-3d-8")
    with pytest.raises(InputError, match="--samples: protocol h36m-3d-8 .* takes no such option"):
        evaluate_samples(xyz, other, samples=5)


# ------------------------------------------------------------------------------- CMD, FID, Human3.6M


def _fid_classifier(path: Path) -> Path:
    from posecast.metrics.fid import FIDClassifier

    torch.manual_seed(0)
    torch.save({"model": FIDClassifier(48).state_dict()}, path)
    return path


def test_h36m_cmd_with_belfusions_constants_and_fid_with_a_classifier_of_its_layout(
    small_h36m_positions_store, tmp_path, capsys
):
    classifier = _fid_classifier(tmp_path / "h36m_classifier.pth")
    store = str(small_h36m_positions_store)
    base = ["baseline", "constant-velocity", "--protocol", "h36m-dlow", "--data", store, "--fid-classifier"]
    assert _quiet(main, [*base, str(classifier), "--json", str(tmp_path / "r.json")]) == 0
    result = json.loads((tmp_path / "r.json").read_text())
    assert result["cmd"]["constants"] == "BeLFusion's Human3.6M constants" and result["rules"]["all"]["cmd"] > 0
    assert result["fid"]["initial_state"] == "random" and result["fid"]["seeds"] == [0, 1, 2]
    draws = result["fid"]["draws"]["all"]
    assert len(draws) == 3 and result["rules"]["all"]["fid"] == pytest.approx(np.mean(draws))
    assert result["rules"]["all"]["fid_std"] == pytest.approx(np.std(draws, ddof=1))
    assert _quiet(main, [*base, str(classifier), "--fid-state", "zeros", "--json", str(tmp_path / "z.json")]) == 0
    zeros = json.loads((tmp_path / "z.json").read_text())
    assert zeros["fid"]["initial_state"] == "zeros" and zeros["fid"]["seeds"] is None
    assert len(zeros["fid"]["draws"]["all"]) == 1 and zeros["rules"]["all"]["fid_std"] == 0
    capsys.readouterr()
    assert main(["report", str(tmp_path / "r.json")]) == 0
    printed = capsys.readouterr().out
    assert (
        "FID (random initial state, seeds 0, 1, 2)" in printed and "CMD with BeLFusion's Human3.6M constants" in printed
    )


# ------------------------------------------------------------------------------- the report


def test_the_report_prints_the_published_rows_beside_a_run_of_the_benchmarks_windows(
    designed, tmp_path, capsys, tiny_stars
):
    _, store = designed
    result = _quiet(evaluate_samples, tiny_stars(), _quiet(protocol_samples, store, "humaneva-dlow"))
    benchmark = {**result, "n_samples": 188, "windows_sha256": HUMANEVA_SHA256, "preset": "stars-released"}
    (tmp_path / "run.json").write_text(json.dumps(benchmark))
    header, rows = comparison_table(group_runs([load_run(tmp_path / "run.json")]), layout="stochastic")
    assert header[:4] == ["model", "rule", "windows", "K"] and header[4:9] == ["APD", "ADE", "FDE", "MMADE", "MMFDE"]
    assert [row[:2] for row in rows[:2]] == [["stars-released", "all"], ["stars-released", "skip-singletons"]]
    published = {row[0].split(" (")[0]: row for row in rows[2:]}
    assert list(published) == ["DLow", "DivSamp", "STARS", "HumanMAC", "SLD"]
    assert published["STARS"][1:9] == ["skip-singletons", "4", "50", "6.0310", "0.2170", "0.2410", "0.3280", "0.3210"]
    caption = table_caption("humaneva-dlow", header, rows)
    for words in ("metres", "whole pose vector", "√14 ≈ 3.7", "K = 50", "all = 5 windows", "published rows"):
        assert words in caption, words
    (tmp_path / "other.json").write_text(json.dumps({**benchmark, "samples": 10}))  # another K: no published rows
    _, rows = comparison_table(group_runs([load_run(tmp_path / "other.json")]), layout="stochastic")
    assert len(rows) == 2 and rows[0][0] == "stars-released (K = 10)"
    assert main(["report", str(tmp_path / "run.json"), "--out", str(tmp_path / "report")]) == 0
    text = (tmp_path / "report" / "report.md").read_text()
    assert "## model × averaging rule" in text and "STARS (published: Xu, Wang & Gui, ECCV 2022)" in text
    assert (tmp_path / "report" / "errors.png").stat().st_size > 0
    assert STOCHASTIC.curves == {"ade": "best-of-K error (m, whole pose)"}


def test_an_exp_map_store_is_refused_by_the_stochastic_protocols_and_a_positions_store_by_the_others(
    small_h36m_store, small_humaneva_store
):
    with pytest.raises(InputError, match="holds expmap values .* not the joint positions in metres protocol h36m-dlow"):
        protocol_samples(small_h36m_store, "h36m-dlow")
    with pytest.raises(InputError, match="holds joint positions in metres"):
        protocol_samples(small_humaneva_store, "h36m-3d-256")
