"""``posecast render``: bad outputs, damaged checkpoints, predictions, motion files and stores, bad numbers."""

from __future__ import annotations

import pytest

from .kit import (
    Case,
    amass_cases,
    bad_predictions,
    binary_text,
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


def _render(w, d, predictions):
    return s("render", predictions, "--skeleton", "smpl", "--out", existing(d, "out.png"))


CASES = [
    *file_output_cases("render", lambda w, o: s("render", w.preds, "--skeleton", "smpl", "--out", o), ".png"),
    output_is_input_case(
        "render",
        lambda w, d: s("render", d / "p.npz", "--skeleton", "smpl", "--out", d / "p.npz"),
        copy_of("preds", "p.npz"),
        "p.npz",
    ),
    *checkpoint_cases(
        "render",
        lambda w, d, c: s(
            "render", "--checkpoint", c, "--protocol", "amass-spl", "--data", w.store, "--out", existing(d, "out.png")
        ),
    ),
    *prediction_cases("render", _render, unreadable="cannot read npz archive"),
    Case(
        "render-target-not-rotations",
        lambda w, d: _render(w, d, d / "bad.npz"),
        "target",
        "not made of rotation",
        setup=bad_predictions("not-rotations"),
    ),
    *amass_cases(
        "render", lambda w, d: s("render", d / "raw" / "train" / "A" / "bad_poses.npz", "--out", existing(d, "out.png"))
    ),
    *bvh_cases("render", lambda w, d: s("render", d / "raw" / "bad.bvh", "--out", existing(d, "out.gif"))),
    *(
        Case(
            f"render-{dataset}-binary-text",
            lambda w, d: s("render", d / "raw" / "x.txt", "--out", d / "o.png"),
            "x.txt",
            "not a text table",
            setup=binary_text("x.txt"),
        )
        for dataset in ("h36m", "cmu")
    ),
    *store_cases(
        "render",
        lambda w, d: s(
            "render", "--checkpoint", w.run, "--protocol", "amass-spl", "--data", d / "store", "--out", d / "o.gif"
        ),
    ),
    *numbers(
        [
            (
                "render-every-zero",
                lambda w, d: s("render", w.bvh, "--out", d / "o.png", "--every", "0"),
                "--every",
                "must be at least 1",
            ),
            (
                "render-fps-nan",
                lambda w, d: s("render", w.preds, "--skeleton", "smpl", "--out", d / "o.gif", "--fps", "nan"),
                "--fps",
                "expected a finite number",
            ),
            (
                "render-sample-negative",
                lambda w, d: s("render", w.preds, "--skeleton", "smpl", "--out", d / "o.gif", "--sample=-1"),
                "--sample",
                "must not be negative",
            ),
            (
                "render-seed-frames-negative",
                lambda w, d: s("render", w.bvh, "--out", d / "o.gif", "--seed-frames=-2"),
                "--seed-frames",
                "must not be negative",
            ),
            (
                "render-start-beyond",
                lambda w, d: s("render", w.bvh, "--out", d / "o.gif", "--start", "100000"),
                "--start",
                "is outside the 40 frames",
            ),
        ]
    ),
    *usage(
        "render",
        {
            "skeleton": (["render", "x.npz", "--out", "y.png", "--skeleton", "robot"], "robot", "invalid choice"),
            "suffix": (["render", "PREDS", "--skeleton", "smpl", "--out", "OUT.jpg"], "o.jpg", "output must be .png"),
            "nothing": (["render", "--out", "OUT.png"], "INPUT", "give an INPUT file"),
        },
    ),
]


@pytest.mark.parametrize("case", CASES, ids=lambda c: c.id)
def test_bad_input(case, check_bad_input):
    check_bad_input(case)
