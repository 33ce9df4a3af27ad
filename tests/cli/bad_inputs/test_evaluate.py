"""``posecast evaluate``: bad outputs, damaged checkpoints and stores, bad numbers and arguments."""

from __future__ import annotations

import shutil

import pytest

from .kit import (
    Case,
    checkpoint_cases,
    copy_of,
    existing,
    file_output_cases,
    other_amass_store_cases,
    output_is_input_case,
    positions_store,
    s,
    store_cases,
    usage,
)


def _run_whose_eval_is_a_file(w, d):
    """A copy of the good run whose ``eval`` is a file: its result cannot be written (found before the work)."""
    shutil.copytree(w.run, d / "run")
    shutil.rmtree(d / "run" / "eval", ignore_errors=True)
    (d / "run" / "eval").write_text("not a folder\n")


CASES = [
    Case(
        "evaluate-samples-on-a-protocol-of-one-future",
        lambda w, d: s("evaluate", w.ckpt, "--protocol", "amass-spl", "--data", w.store, "--samples", "5"),
        "--samples",
        "predicts one future a window and takes no such option",
    ),
    Case(
        "evaluate-rotation-model-on-a-stochastic-protocol",
        lambda w, d: s("evaluate", w.ckpt, "--protocol", "humaneva-dlow", "--data", positions_store()),
        "skeleton 'smpl'",
        "does not match protocol humaneva-dlow",
    ),
    Case(
        "evaluate-fid-classifier-missing",
        lambda w, d: s(
            "evaluate", w.ckpt, "--protocol", "amass-spl", "--data", w.store, "--fid-classifier", d / "missing.pth"
        ),
        "--fid-classifier",
        "takes no such option",
    ),
    Case(
        "evaluate-run-eval-not-a-folder",
        lambda w, d: s("evaluate", d / "run", "--protocol", "amass-spl", "--data", w.store),
        "eval",
        "is a file, not a folder",
        setup=_run_whose_eval_is_a_file,
    ),
    *file_output_cases(
        "evaluate",
        lambda w, o: s("evaluate", w.ckpt, "--protocol", "amass-spl", "--data", w.store, "--json", o),
        ".json",
    ),
    output_is_input_case(
        "evaluate",
        lambda w, d: s("evaluate", d / "c.pt", "--protocol", "amass-spl", "--data", w.store, "--json", d / "c.pt"),
        copy_of("ckpt", "c.pt"),
        "c.pt",
    ),
    *checkpoint_cases(
        "evaluate",
        lambda w, d, c: s(
            "evaluate", c, "--protocol", "amass-spl", "--data", w.store, "--json", existing(d, "out.json")
        ),
    ),
    *store_cases(
        "evaluate",
        lambda w, d: s(
            "evaluate", w.ckpt, "--protocol", "amass-spl", "--data", d / "store", "--json", existing(d, "out.json")
        ),
    ),
    *other_amass_store_cases(
        "evaluate", lambda w, store, protocol: s("evaluate", w.ckpt, "--protocol", protocol, "--data", store)
    ),
    Case(
        "evaluate-target-frames-zero",
        lambda w, d: s("evaluate", w.ckpt, "--protocol", "amass-spl", "--data", w.store, "--target-frames", "0"),
        "--target-frames",
        "must be at least 1",
    ),
    *usage(
        "evaluate",
        {
            "protocol": (["evaluate", "CKPT", "--protocol", "nope", "--data", "STORE"], "nope", "unknown protocol"),
            "protocol-near-miss": (
                ["evaluate", "CKPT", "--protocol", "amass-spll", "--data", "STORE"],
                "amass-spll",
                "did you mean 'amass-spl'?",
            ),
            "data-missing": (
                ["evaluate", "CKPT", "--protocol", "amass-spl", "--data", "MISSING"],
                "missing",
                "no such data folder",
            ),
            "data-a-file": (
                ["evaluate", "CKPT", "--protocol", "amass-spl", "--data", "PREDS"],
                "preds.npz",
                "needs a prepared store",
            ),
            "checkpoint-is-a-store": (
                ["evaluate", "STORE", "--protocol", "amass-spl", "--data", "STORE"],
                "store",
                "no checkpoints",
            ),
        },
    ),
]


@pytest.mark.parametrize("case", CASES, ids=lambda c: c.id)
def test_bad_input(case, check_bad_input):
    check_bad_input(case)
