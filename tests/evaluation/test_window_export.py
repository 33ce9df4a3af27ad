"""The windows a protocol scores, exported for outside code, and score's check of them."""

from __future__ import annotations

import json
import warnings

import numpy as np
import pytest
import torch

from posecast import api
from posecast.cli import main
from posecast.data.store import MotionStore
from posecast.errors import InputError
from posecast.evaluation import family_of, get_protocol, list_protocols, score
from posecast.evaluation.window_export import expected_windows, protocol_windows, window_fingerprint
from posecast.rotations import expmap_to_rotmat

# one small data source per dataset of the registry (synthetic stands in for AMASS; BVH scores a store's own skeleton)
DATA = {"h36m": "small_h36m_store", "cmu": "small_cmu_store", "amass": "synthetic", "humaneva": "small_humaneva_store"}
EXPORTABLE = [p for p in list_protocols() if get_protocol(p).dataset in DATA]


def _data(request, name: str):
    data = DATA[get_protocol(name).dataset]
    return data if data == "synthetic" else request.getfixturevalue(data)


def _quiet(fn, *args, **kwargs):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the small folders hold 2 of 15 (8) actions
        return fn(*args, **kwargs)


def _zero_velocity(seed: np.ndarray, frames: int) -> np.ndarray:
    """What a user writes in numpy: the last seed frame, repeated."""
    return np.repeat(seed[:, -1:], frames, axis=1)


def _numbers(result: dict) -> dict:
    """The numeric leaves of a result dict, by dotted key."""
    out = {}
    for key, value in result.items():
        if isinstance(value, dict):
            out.update({f"{key}.{k}": v for k, v in _numbers(value).items()})
        elif isinstance(value, list) and any(isinstance(v, str) for v in value):
            continue  # names (the stochastic results' per-window subjects and sequences)
        elif isinstance(value, (list, float)) or (isinstance(value, int) and not isinstance(value, bool)):
            out[key] = value
    return out


@pytest.mark.parametrize("name", EXPORTABLE)
def test_windows_then_numpy_zero_velocity_scores_as_the_baseline(request, name):
    data = _data(request, name)
    windows = _quiet(protocol_windows, data, name)
    proto = get_protocol(name)
    assert windows.seed.shape[:2] == (len(windows.target), proto.seed_frames)
    assert windows.target.shape[1] == proto.target_frames and windows.unit == family_of(proto).unit
    pred = _zero_velocity(windows.seed, windows.target.shape[1])
    names = {}
    if family_of(proto).sampled:  # one future a window (K = 1), the windows named by subject, sequence, start
        pred = pred[:, None]
        names = {"subjects": windows.extra["subjects"], "sequences": windows.sequences, "starts": windows.starts}
    got = _quiet(
        score,
        pred,
        windows.target,
        protocol=name,
        rep=None,
        actions=windows.actions,  # AMASS: empty names
        seed=windows.seed,
        fingerprint=windows.fingerprint,
        **names,
    )
    expected = _quiet(api.baseline, "zero-velocity", protocol=name, data=data)
    expected.pop("skipped_actions", None)
    for result in (got, expected):
        result.pop("sampling_seed", None)  # the baseline records its seed; a file's futures have none
    want, have = _numbers(expected), _numbers(got)
    assert have.keys() == want.keys()
    for key in want:
        torch.testing.assert_close(
            torch.tensor(have[key], dtype=torch.float64),
            torch.tensor(want[key], dtype=torch.float64),
            rtol=1e-4,
            atol=1e-6,
        )


def test_the_fingerprint_takes_no_actions_as_empty_names_and_float64_copies_alike():
    target = np.random.default_rng(0).normal(size=(3, 2, 45)).astype(np.float32)
    print_ = window_fingerprint("amass-spl", target)
    assert print_ == window_fingerprint("amass-spl", target.astype(np.float64), np.array(["", "", ""]))
    assert print_.startswith("amass-spl:3:") and print_ != window_fingerprint("amass-spl", target, ["a", "", ""])
    assert print_ != window_fingerprint("amass-spl", target[::-1])


def test_the_windows_are_cut_where_their_sequence_and_start_say(small_h36m_store):
    windows = _quiet(protocol_windows, small_h36m_store, "h36m-srnn")
    store = MotionStore.open(small_h36m_store)
    records = {r.name: r for r in store.records}
    major = list(store.skeleton_object().major_joints)
    proto = get_protocol("h36m-srnn")
    for k in (0, 5, len(windows.target) - 1):
        poses = np.asarray(store.poses(records[windows.sequences[k]]))[:, major]
        start = windows.starts[k]
        frames = poses[start : start + proto.seed_frames + proto.target_frames].reshape(-1, 3 * len(major))
        np.testing.assert_array_equal(np.concatenate([windows.seed[k], windows.target[k]]), frames)
        assert windows.sequences[k].split("/")[1].startswith(windows.actions[k])


def test_the_cli_round_trip_gives_the_baselines_json(small_h36m_store, tmp_path):
    out = tmp_path / "w.npz"
    assert (
        _quiet(main, ["windows", "--protocol", "h36m-3d-256", "--data", str(small_h36m_store), "--out", str(out)]) == 0
    )
    with np.load(out, allow_pickle=False) as f:  # no pickles: any numpy reads it
        arrays = dict(f)
    assert str(arrays["unit"]) == "mm" and arrays["target"].shape[-2:] == (32, 3)
    assert str(arrays["fingerprint"]) == window_fingerprint("h36m-3d-256", arrays["target"], arrays["actions"])
    pred = _zero_velocity(arrays["seed"], arrays["target"].shape[1])
    np.savez(tmp_path / "p.npz", pred=pred, **{k: arrays[k] for k in ("target", "actions", "fingerprint")})
    for extra in ([], ["--data", str(small_h36m_store)]):
        argv = [
            "score",
            "--protocol",
            "h36m-3d-256",
            "--pred",
            str(tmp_path / "p.npz"),
            "--json",
            str(tmp_path / "s.json"),
        ]
        assert _quiet(main, argv + extra) == 0
        base = ["baseline", "zero-velocity", "--protocol", "h36m-3d-256", "--data", str(small_h36m_store)]
        assert _quiet(main, base + ["--json", str(tmp_path / "b.json")]) == 0
        scored, baseline = (json.loads((tmp_path / f).read_text()) for f in ("s.json", "b.json"))
        np.testing.assert_allclose(scored["average"]["mpjpe"], baseline["average"]["mpjpe"], rtol=1e-5)


def test_score_refuses_targets_that_are_not_the_fingerprinted_windows(small_h36m_store):
    windows = _quiet(protocol_windows, small_h36m_store, "h36m-3d-8")
    pred = _zero_velocity(windows.seed, windows.target.shape[1])
    kwargs = {"protocol": "h36m-3d-8", "actions": windows.actions}
    shuffled = windows.target[::-1].copy()
    with pytest.raises(InputError, match="not the windows whose 'fingerprint'"):
        _quiet(score, pred, shuffled, fingerprint=windows.fingerprint, **kwargs)
    with pytest.raises(InputError, match="exported for protocol h36m-3d-8, not h36m-3d-256"):
        _quiet(score, pred, windows.target, fingerprint=windows.fingerprint, **{**kwargs, "protocol": "h36m-3d-256"})
    with pytest.raises(InputError, match="differs from the h36m-3d-8 windows"):
        _quiet(score, pred, shuffled, data=small_h36m_store, **kwargs)
    flat = windows.target.reshape(*windows.target.shape[:2], -1)  # (N, T, 96): the same windows
    assert _quiet(score, pred, flat, data=small_h36m_store, **kwargs)["n_samples"] == len(flat)


def test_score_with_data_compares_the_targets_in_any_representation(small_h36m_store):
    windows = _quiet(protocol_windows, small_h36m_store, "h36m-srnn")
    n, t = windows.target.shape[:2]
    rotmat = expmap_to_rotmat(torch.from_numpy(windows.target).unflatten(-1, (-1, 3))).flatten(-3).numpy()
    pred = np.repeat(rotmat[:, :1], t, axis=1)
    result = _quiet(score, pred, rotmat, protocol="h36m-srnn", actions=windows.actions, data=small_h36m_store)
    assert result["n_samples"] == n
    with pytest.raises(InputError, match="differs from the h36m-srnn windows"):
        _quiet(score, pred, rotmat[::-1].copy(), protocol="h36m-srnn", data=small_h36m_store)


def test_a_window_count_other_than_the_protocols_is_a_warning(small_h36m_store):
    assert expected_windows("h36m-3d-256") == 15 * 256 and expected_windows("h36m-srnn") == 15 * 8
    assert expected_windows("cmu-3d-8") == 8 * 8 and expected_windows("amass-spl") is None
    windows = _quiet(protocol_windows, small_h36m_store, "h36m-3d-256")
    walking = windows.actions == "walking"
    target = windows.target[walking][:100]
    with pytest.warns(UserWarning, match="100 windows scored, the h36m-3d-256 protocol has 3840"):
        score(_zero_velocity(windows.seed[walking][:100], 25), target, protocol="h36m-3d-256")
