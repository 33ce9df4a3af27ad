"""``posecast windows``: bad outputs, damaged stores and skeleton definitions, bad numbers and arguments."""

from __future__ import annotations

import pytest

from .kit import Case, file_output_cases, s, spec_cases, store_cases, usage


def _windows(data, out, protocol="amass-spl"):
    return s("windows", "--protocol", protocol, "--data", data, "--out", out)


CASES = [
    *file_output_cases("windows", lambda w, o: _windows(w.store, o), ".npz"),
    *store_cases("windows", lambda w, d: _windows(d / "store", d / "w.npz")),
    *spec_cases("windows", lambda w, d: _windows(d / "store", d / "w.npz", "bvh-spl")),
    Case(
        "windows-stochastic-exp-map-store",
        lambda w, d: _windows(w.store, d / "w.npz", "h36m-dlow"),
        "store",
        "not the joint positions in metres protocol h36m-dlow reads",
    ),
    Case(
        "windows-target-frames-huge",
        lambda w, d: [*_windows(w.store, d / "w.npz"), "--target-frames", "9999"],
        "target-frames",
        "must lie in 1..60",
    ),
    *usage(
        "windows",
        {
            "protocol": (
                ["windows", "--protocol", "amass", "--data", "STORE", "--out", "W.npz"],
                "amass",
                "unknown protocol",
            ),
            "data-a-file": (
                ["windows", "--protocol", "amass-spl", "--data", "PREDS", "--out", "W.npz"],
                "preds.npz",
                "needs a prepared store",
            ),
            "no-out": (["windows", "--protocol", "amass-spl", "--data", "STORE"], "--out", "arguments are required"),
        },
    ),
]


@pytest.mark.parametrize("case", CASES, ids=lambda c: c.id)
def test_bad_input(case, check_bad_input):
    check_bad_input(case)
