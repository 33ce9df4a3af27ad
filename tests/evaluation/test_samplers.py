"""Window samplers are entries: each carries its windows, its longest target and whether it needs a store,
and a new sampler is one entry that a protocol names and `baseline`, `windows`, `score` and validation follow."""

from __future__ import annotations

import dataclasses
import json
import warnings

import numpy as np
import pytest

from posecast.cli import main
from posecast.errors import InputError
from posecast.evaluation import SAMPLERS, Sampler, register_protocol, register_sampler, sampler_of
from posecast.evaluation.protocols import PROTOCOLS
from posecast.evaluation.samples import ProtocolSamples, protocol_records, protocol_samples, synthetic_store
from posecast.evaluation.window_export import expected_windows
from posecast.training.validation import make_validator

# one small data source per dataset (synthetic stands in for AMASS), as tests/evaluation/test_protocols.py
DATA = {
    "h36m": "small_h36m_store",
    "cmu": "small_cmu_store",
    "amass": "synthetic",
    "amass-3d": "small_amass3d_store",
    "3dpw": "small_3dpw_store",
    "humaneva": "small_humaneva_store",
    "h36m-positions": "small_h36m_positions_store",
}
CASES = [(name, p.name) for name in SAMPLERS for p in PROTOCOLS.values() if p.sampler == name and p.dataset in DATA]


def _data(request, protocol):
    data = DATA[PROTOCOLS[protocol].dataset]
    return data if data == "synthetic" else request.getfixturevalue(data)


def _quiet(function, *args, **kwargs):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the small folders hold 2 of 15 (8) actions
        return function(*args, **kwargs)


def test_every_sampler_is_used_by_a_protocol():
    assert {name for name, _ in CASES} == set(SAMPLERS)


@pytest.mark.parametrize(("sampler", "protocol"), CASES)
def test_a_sampler_bounds_the_target_and_says_whether_it_needs_a_store(request, sampler, protocol, tmp_path):
    entry, proto = SAMPLERS[sampler], PROTOCOLS[protocol]
    assert sampler_of(proto) is entry
    data = _data(request, protocol)
    longest = entry.longest_target(proto)
    assert _quiet(protocol_samples, data, protocol, target_frames=longest).target.shape[1] == longest
    with pytest.raises(InputError, match=f"--target-frames must lie in 1..{longest} for protocol {protocol}"):
        protocol_samples(data, protocol, target_frames=longest + 1)
    if entry.needs_store:
        with pytest.raises(InputError, match="needs a prepared store"):
            protocol_samples(tmp_path, protocol)
    assert expected_windows(protocol) == entry.expected(proto)


# ------------------------------------------------------------------------------- a new sampler


def _last_windows(store, proto, split: str, target_frames: int) -> ProtocolSamples:
    """The last seed + target frames of every sequence of ``split`` long enough for them."""
    full = proto.seed_frames + proto.target_frames
    records = [r for r in protocol_records(store, proto, split) if r.length >= full]
    starts = np.array([r.length - full for r in records], dtype=np.int64)
    frames = store.gather([r.id for r in records], starts, proto.seed_frames + target_frames)
    return ProtocolSamples(
        proto,
        frames[:, : proto.seed_frames],
        frames[:, proto.seed_frames :],
        None,
        skeleton=store.skeleton_object(),
        split=split,
        sequences=np.array([r.name for r in records], dtype=str),
        starts=starts,
    )


LAST = Sampler(
    "last",
    "the last window of every sequence",
    windows=_last_windows,
    longest_target=lambda proto: proto.target_frames,
)


@pytest.fixture
def last_protocol():
    register_sampler(LAST)
    try:
        yield register_protocol(dataclasses.replace(PROTOCOLS["amass-spl"], name="amass-last", sampler="last"))
    finally:
        PROTOCOLS.pop("amass-last", None)
        SAMPLERS.pop("last")


def test_a_new_sampler_is_one_entry(last_protocol, tmp_path, capsys):
    store = synthetic_store()
    tested = [r for r in store.sequences("test") if r.length >= 180]
    out = tmp_path / "zero.json"
    assert (
        main(["baseline", "zero-velocity", "--protocol", "amass-last", "--data", "synthetic", "--json", str(out)]) == 0
    )
    result = json.loads(out.read_text())
    assert result["protocol"] == "amass-last" and result["n_samples"] == len(tested)
    assert "amass-last" in capsys.readouterr().out

    # its windows leave for outside code and come back scored, the fingerprint checked
    windows = tmp_path / "windows.npz"
    assert main(["windows", "--protocol", "amass-last", "--data", "synthetic", "--out", str(windows)]) == 0
    exported = np.load(windows)
    starts = [r.length - 180 for r in tested]
    assert exported["starts"].tolist() == starts and exported["sequences"].tolist() == [r.name for r in tested]
    predictions = tmp_path / "predictions.npz"
    np.savez(predictions, pred=exported["target"], target=exported["target"], fingerprint=exported["fingerprint"])
    assert main(["score", "--pred", str(predictions), "--protocol", "amass-last", "--json", str(out)]) == 0
    assert max(json.loads(out.read_text())["per_frame"]["joint_angle"]) < 1e-3  # the truth scores (almost) 0

    # validation during training cuts the protocol's windows of the validation split
    validate = make_validator(store, protocol="amass-last")
    assert validate.samples.split == "validation" and validate.samples.target.shape[1] == 24


def test_a_shift_goes_with_a_sampler_that_steps_by_it(last_protocol):
    with pytest.raises(ValueError, match="a positive shift goes with a sampler that steps by it"):
        register_protocol(dataclasses.replace(PROTOCOLS["amass-last"], name="amass-last-5", shift=5))
    with pytest.raises(ValueError, match="sampler='every'"):
        register_protocol(dataclasses.replace(PROTOCOLS["amass-last"], name="amass-every", sampler="every"))
    assert "amass-last-5" not in PROTOCOLS and "amass-every" not in PROTOCOLS
