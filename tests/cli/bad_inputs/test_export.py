"""``posecast export``: bad outputs, damaged checkpoints, predictions, motion files and stores, bad numbers."""

from __future__ import annotations

import pytest

from .kit import (
    Case,
    amass_cases,
    bad_predictions,
    bvh_cases,
    checkpoint_cases,
    copy_of,
    existing,
    file_output_cases,
    numbers,
    output_is_input_case,
    prediction_cases,
    s,
    store_cases,
    usage,
)


def _export(w, d, predictions):
    return s("export", "bvh", predictions, "--skeleton", "smpl", "--out", existing(d, "out.bvh"))


def _from_checkpoint(checkpoint, store, out):
    return s("export", "bvh", "--checkpoint", checkpoint, "--protocol", "amass-spl", "--data", store, "--out", out)


CASES = [
    *file_output_cases("export", lambda w, o: s("export", "bvh", w.bvh, "--out", o), ".bvh"),
    *file_output_cases("export-ckpt", lambda w, o: _from_checkpoint(w.run, w.store, o), ".bvh"),
    output_is_input_case(
        "export",
        lambda w, d: s("export", "bvh", d / "w.bvh", "--out", d / "w.bvh"),
        copy_of("bvh", "w.bvh"),
        "w.bvh",
    ),
    *checkpoint_cases("export", lambda w, d, c: _from_checkpoint(c, w.store, existing(d, "out.bvh"))),
    *prediction_cases("export", _export, unreadable="cannot read npz archive"),
    Case(
        "export-target-not-rotations",
        lambda w, d: [*_export(w, d, d / "bad.npz"), "--track", "target"],
        "target",
        "not made of rotation",
        setup=bad_predictions("not-rotations"),
    ),
    *amass_cases(
        "export",
        lambda w, d: s("export", "bvh", d / "raw" / "train" / "A" / "bad_poses.npz", "--out", existing(d, "out.bvh")),
    ),
    *bvh_cases("export", lambda w, d: s("export", "bvh", d / "raw" / "bad.bvh", "--out", existing(d, "out.bvh"))),
    *store_cases("export", lambda w, d: _from_checkpoint(w.run, d / "store", d / "o.bvh")),
    *numbers(
        [
            (
                "export-scale-nan",
                lambda w, d: s("export", "bvh", w.bvh, "--out", d / "o.bvh", "--scale", "nan"),
                "--scale",
                "expected a finite number",
            ),
            (
                "export-scale-zero",
                lambda w, d: s("export", "bvh", w.bvh, "--out", d / "o.bvh", "--scale", "0"),
                "--scale",
                "must be positive",
            ),
            (
                "export-scale-inf",
                lambda w, d: s("export", "bvh", w.bvh, "--out", d / "o.bvh", "--scale", "inf"),
                "--scale",
                "expected a finite number",
            ),
            (
                "export-fps-zero",
                lambda w, d: s("export", "bvh", w.preds, "--skeleton", "smpl", "--out", d / "o.bvh", "--fps", "0"),
                "--fps",
                "must be positive",
            ),
            (
                "export-start-negative",
                lambda w, d: s("export", "bvh", w.bvh, "--out", d / "o.bvh", "--start=-1"),
                "--start",
                "must not be negative",
            ),
            (
                "export-frames-zero",
                lambda w, d: s("export", "bvh", w.bvh, "--out", d / "o.bvh", "--frames", "0"),
                "--frames",
                "must be at least 1",
            ),
            (
                "export-sample-out-of-range",
                lambda w, d: s("export", "bvh", w.preds, "--skeleton", "smpl", "--out", d / "o.bvh", "--sample", "9"),
                "--sample",
                "is outside the 2 samples",
            ),
        ]
    ),
    *usage(
        "export",
        {
            "format": (["export", "fbx", "x", "--out", "y"], "fbx", "invalid choice"),
            "suffix": (
                ["export", "bvh", "PREDS", "--skeleton", "smpl", "--out", "OUT.fbx"],
                "o.fbx",
                "must end in .bvh",
            ),
        },
    ),
]


@pytest.mark.parametrize("case", CASES, ids=lambda c: c.id)
def test_bad_input(case, check_bad_input):
    check_bad_input(case)
