"""``posecast baseline``: bad outputs, damaged stores and skeleton definitions, bad numbers and arguments."""

from __future__ import annotations

import pytest

from posecast.data.prepare import prepare

from .kit import (
    Case,
    file_output_cases,
    humaneva_chunks,
    other_amass_store_cases,
    positions_npz,
    positions_store,
    s,
    spec_cases,
    store_cases,
    usage,
)


def _positions_store(w, d):
    """A store of joint positions (``posecast prepare humaneva``) where a protocol reads exp-maps."""
    raw = positions_npz(d / "raw" / "data_3d_humaneva15.npz", humaneva_chunks())
    prepare("humaneva", raw=raw, out=d / "store", progress=False)


def _stochastic(*more):
    return lambda w, d: s(
        "baseline",
        "zero-velocity",
        "--protocol",
        "humaneva-dlow",
        "--data",
        positions_store(),
        *more,
        "--json",
        d / "o",
    )


CASES = [
    Case(
        "baseline-samples-on-a-protocol-of-one-future",
        lambda w, d: s("baseline", "zero-velocity", "--protocol", "amass-spl", "--data", w.store, "--samples", "5"),
        "--samples",
        "predicts one future a window and takes no such option; it goes with humaneva-dlow, h36m-dlow",
    ),
    Case("baseline-samples-zero", _stochastic("--samples", "0"), "--samples", "must be at least 1"),
    Case("baseline-seed-negative", _stochastic("--seed", "-1"), "--seed", "must not be negative"),
    Case(
        "baseline-fid-state-unknown",
        lambda w, d: _stochastic("--fid-classifier", d / "c.pth", "--fid-state", "blue")(w, d),
        "--fid-state='blue'",
        "expected one of ['random', 'zeros']",
    ),
    Case(
        "baseline-fid-draws-zero",
        lambda w, d: _stochastic("--fid-classifier", d / "c.pth", "--fid-draws", "0")(w, d),
        "--fid-draws",
        "must be at least 1",
    ),
    Case(
        "baseline-stochastic-exp-map-store",
        lambda w, d: s("baseline", "zero-velocity", "--protocol", "humaneva-dlow", "--data", w.store),
        "store",
        "holds expmap values (a generated store), not the joint positions in metres protocol humaneva-dlow reads",
    ),
    *file_output_cases(
        "baseline",
        lambda w, o: s("baseline", "zero-velocity", "--protocol", "amass-spl", "--data", w.store, "--json", o),
        ".json",
    ),
    *store_cases(
        "baseline", lambda w, d: s("baseline", "zero-velocity", "--protocol", "amass-spl", "--data", d / "store")
    ),
    *spec_cases(
        "baseline", lambda w, d: s("baseline", "zero-velocity", "--protocol", "bvh-spl", "--data", d / "store")
    ),
    *other_amass_store_cases(
        "baseline", lambda w, store, protocol: s("baseline", "zero-velocity", "--protocol", protocol, "--data", store)
    ),
    Case(
        "baseline-positions-store",
        lambda w, d: s("baseline", "zero-velocity", "--protocol", "h36m-3d-256", "--data", d / "store"),
        "store",
        "holds joint positions in metres (a `posecast prepare humaneva` store), not the exp-maps protocol h36m-3d-256",
        setup=_positions_store,
    ),
    Case(
        "baseline-target-frames-huge",
        lambda w, d: s(
            "baseline", "zero-velocity", "--protocol", "amass-spl", "--data", w.store, "--target-frames", "9999"
        ),
        "target-frames",
        "must lie in 1..60",
    ),
    *usage(
        "baseline",
        {
            "name": (["baseline", "oracle", "--protocol", "amass-spl", "--data", "STORE"], "oracle", "invalid choice"),
            "data-a-file": (
                ["baseline", "zero-velocity", "--protocol", "amass-spl", "--data", "PREDS"],
                "preds.npz",
                "needs a prepared store",
            ),
        },
    ),
]


@pytest.mark.parametrize("case", CASES, ids=lambda c: c.id)
def test_bad_input(case, check_bad_input):
    check_bad_input(case)
