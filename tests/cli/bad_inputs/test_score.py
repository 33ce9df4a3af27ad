"""``posecast score``: bad outputs, damaged prediction files, bad arguments."""

from __future__ import annotations

import numpy as np
import pytest

from .kit import (
    Case,
    bad_predictions,
    copy_of,
    existing,
    file_output_cases,
    output_is_input_case,
    prediction_cases,
    rotmats,
    s,
    sampled_predictions,
    usage,
    write,
)


def _h36m_positions(n: int = 4, t: int = 10) -> np.ndarray:
    """``(n, t, 96)`` positions in mm of the H3.6M skeleton in random poses (all 32 joints)."""
    import torch

    from posecast.rotations import expmap_to_rotmat
    from posecast.skeleton import get_skeleton

    rng = np.random.default_rng(0)
    rot = expmap_to_rotmat(torch.as_tensor(rng.normal(scale=0.3, size=(n, t, 32, 3))))
    return get_skeleton("h36m").positions_mm(rot).reshape(n, t, 96).numpy()


def _positions_file(change):
    """A predictions file of H3.6M positions whose pred and target ``change(mm)`` spoils."""

    def setup(w, d):
        mm = _h36m_positions()
        np.savez(d / "bad.npz", pred=change(mm + 3.0), target=change(mm))

    return setup


def _metres_with_an_outlier(mm):
    metres = mm / 1000
    metres[0, 0, 3] = 50.0  # one value far above any body's metres: the largest |x| alone passes for mm
    return metres


#: kind → (protocol, change of the mm positions, what the line names, the problem)
POSITIONS_DAMAGE = {
    "as-expmaps": ("h36m-srnn", lambda mm: mm, "pred", "look like joint positions (mm)"),
    "centimetres": ("h36m-3d-8", lambda mm: mm / 10, "pred", "it looks like centimetres"),
    "metres-with-an-outlier": ("h36m-3d-8", _metres_with_an_outlier, "pred", "it looks like metres"),
    "huge": ("h36m-3d-8", lambda mm: mm * 1e200, "pred", "no body is that large"),
}


def _flipped_byte(w, d):
    """A predictions file whose stored ``pred`` has one byte flipped after it was written: its CRC-32 fails
    (a member mapped from the file skipped zipfile's check, and the flipped number was scored)."""
    np.savez(d / "bad.npz", pred=rotmats(2, 6), target=rotmats(2, 6, seed=1))
    data = bytearray((d / "bad.npz").read_bytes())
    data[data.find(b"pred.npy") + 300] ^= 0x01
    (d / "bad.npz").write_bytes(bytes(data))


#: text of POSECAST_THREADS → the problem (the same counts as --threads; 100000 crashed torch's thread pool)
THREAD_COUNTS = {
    "superscript": ("²", "expected a whole number of threads"),
    "twenty-digits": ("9" * 20, "more torch threads than the"),
    "hundred-thousand": ("100000", "more torch threads than the"),
}

LONG_NAME = "x" * 300  # longer than a file name may be (255 bytes)


def _nan(arrays):
    pred = arrays["pred"].copy()
    pred[3, 1, 10, 5, 0] = np.nan
    return {**arrays, "pred": pred}


def _set(key, change):
    return lambda arrays: {**arrays, key: change(arrays)}


#: kind → (change of the windows file's arrays, keys left out, what the line names, the problem): K futures a window
STOCHASTIC_DAMAGE = {
    "no-k-axis": (_set("pred", lambda a: a["pred"][:, 0]), (), "pred", "a K axis even for one future"),
    "k-axis-first": (
        _set("pred", lambda a: a["pred"].swapaxes(0, 1)),
        (),
        "pred",
        "the layout is (windows, K, frames, joints, 3)",
    ),
    "frames-before-k": (
        _set("pred", lambda a: np.repeat(a["pred"].swapaxes(1, 2)[:, :, :1], 2, axis=2)),
        (),
        "pred",
        "does not hold K futures of the 12 windows × 60 frames",
    ),
    "joints": (_set("pred", lambda a: a["pred"][..., :13, :]), (), "pred", "the joints 14 (the scored ones"),
    "nan": (_nan, (), "pred", "NaN"),
    "millimetres": (_set("pred", lambda a: a["pred"] * 1000), (), "pred", "it looks like millimetres"),
    "target-millimetres": (_set("target", lambda a: a["target"] * 1000), (), "target", "it looks like millimetres"),
    "fewer-windows": (_set("pred", lambda a: a["pred"][:-1]), (), "pred", "does not hold K futures of the 12 windows"),
    "no-seed": (None, ("seed",), "seed", "the multimodal sets are built from the windows' observations"),
    "other-targets": (
        _set("target", lambda a: a["target"] + np.float32(0.001)),
        (),
        "fingerprint",
        "are not the windows whose 'fingerprint'",
    ),
    "subjects-numbers": (
        _set("subjects", lambda a: np.arange(len(a["target"]))),
        (),
        "'subjects'",
        "expected subject names",
    ),
}


def _score(w, d, predictions):
    return s("score", "--protocol", "amass-spl", "--pred", predictions, "--json", existing(d, "out.json"))


CASES = [
    *file_output_cases(
        "score", lambda w, o: s("score", "--protocol", "amass-spl", "--pred", w.preds, "--json", o), ".json"
    ),
    output_is_input_case(
        "score",
        lambda w, d: s("score", "--protocol", "amass-spl", "--pred", d / "p.npz", "--json", d / "p.npz"),
        copy_of("preds", "p.npz"),
        "p.npz",
    ),
    *prediction_cases("score", _score, unreadable="not a readable .npz file"),
    Case(
        "score-predictions-no-target",
        lambda w, d: _score(w, d, d / "bad.npz"),
        "bad.npz",
        "missing array(s) target",
        setup=bad_predictions("no-target"),
    ),
    Case(
        "score-target-not-rotations",
        lambda w, d: _score(w, d, d / "bad.npz"),
        "target",
        "not made of rotation",
        setup=bad_predictions("not-rotations"),
    ),
    Case(
        "score-actions-numbers",
        lambda w, d: _score(w, d, d / "bad.npz"),
        "'actions'",
        "expected action names",
        setup=lambda w, d: np.savez(
            d / "bad.npz", pred=rotmats(2, 6), target=rotmats(2, 6), actions=np.array([1.5, 2.5])
        ),
    ),
    Case(
        "score-fingerprint-of-other-targets",
        lambda w, d: _score(w, d, d / "bad.npz"),
        "fingerprint",
        "are not the windows",
        setup=lambda w, d: np.savez(
            d / "bad.npz", pred=rotmats(2, 6), target=rotmats(2, 6), fingerprint=np.array("amass-spl:2:" + "0" * 64)
        ),
    ),
    Case(
        "score-fingerprint-of-another-protocol",
        lambda w, d: _score(w, d, d / "bad.npz"),
        "fingerprint",
        "exported for protocol h36m-srnn",
        setup=lambda w, d: np.savez(
            d / "bad.npz", pred=rotmats(2, 6), target=rotmats(2, 6), fingerprint=np.array("h36m-srnn:2:" + "0" * 64)
        ),
    ),
    Case(
        "score-fingerprint-without-separator",
        lambda w, d: _score(w, d, d / "bad.npz"),
        "'fingerprint' 'amass-spl'",
        "not a window fingerprint",
        setup=lambda w, d: np.savez(
            d / "bad.npz", pred=rotmats(2, 6), target=rotmats(2, 6), fingerprint=np.array("amass-spl")
        ),
    ),
    Case(
        "score-predictions-crc-mismatch",
        lambda w, d: _score(w, d, d / "bad.npz"),
        "bad.npz",
        "member 'pred.npy' fails its CRC-32 check",
        setup=_flipped_byte,
    ),
    Case(
        "score-json-name-too-long",
        lambda w, d: s("score", "--protocol", "amass-spl", "--pred", w.preds, "--json", d / f"{LONG_NAME}.json"),
        "--json file",
        "File name too long",
    ),
    *(
        Case(
            f"score-threads-variable-{kind}",
            lambda w, d: s("score", "--protocol", "amass-spl", "--pred", w.preds),
            f"POSECAST_THREADS={text}" if kind != "superscript" else "POSECAST_THREADS='²'",
            reason,
            env=(("POSECAST_THREADS", text),),
        )
        for kind, (text, reason) in THREAD_COUNTS.items()
    ),
    Case(
        "score-fingerprint-numbers",
        lambda w, d: _score(w, d, d / "bad.npz"),
        "'fingerprint'",
        "expected the fingerprint",
        setup=lambda w, d: np.savez(d / "bad.npz", pred=rotmats(2, 6), target=rotmats(2, 6), fingerprint=np.ones(3)),
    ),
    Case(
        "score-data-other-windows",
        lambda w, d: [*_score(w, d, w.preds), "--data", str(w.store)],
        "target",
        "is not the amass-spl windows",
    ),
    *(
        Case(
            f"score-positions-{kind}",
            lambda w, d, p=protocol: s("score", "--protocol", p, "--pred", d / "bad.npz", "--json", d / "o.json"),
            where,
            reason,
            setup=_positions_file(change),
        )
        for kind, (protocol, change, where, reason) in POSITIONS_DAMAGE.items()
    ),
    Case(
        "score-predictions-json",
        lambda w, d: s("score", "--protocol", "amass-spl", "--pred", d / "p.json"),
        "p.json",
        "neither a zip of arrays nor an .npy array",
        setup=lambda w, d: write(d / "p.json", '{"pred": [[1, 2]], "target": [[1, 2]]}\n'),
    ),
    *(
        Case(
            f"score-stochastic-{kind}",
            lambda w, d: s("score", "--protocol", "humaneva-dlow", "--pred", d / "bad.npz", "--json", d / "o.json"),
            where,
            reason,
            setup=sampled_predictions(change, drop=drop),
        )
        for kind, (change, drop, where, reason) in STOCHASTIC_DAMAGE.items()
    ),
    Case(
        "score-stochastic-fid-on-humaneva",
        lambda w, d: s(
            "score", "--protocol", "humaneva-dlow", "--pred", d / "bad.npz", "--fid-classifier", d / "c.pth"
        ),
        "--fid-classifier",
        "FID is defined on h36m-dlow only",
        setup=sampled_predictions(),
    ),
    Case(
        "score-stochastic-fid-state-alone",
        lambda w, d: s("score", "--protocol", "humaneva-dlow", "--pred", d / "bad.npz", "--fid-state", "zeros"),
        "--fid-state",
        "go with --fid-classifier",
        setup=sampled_predictions(),
    ),
    Case(
        "score-fid-on-a-protocol-of-one-future",
        lambda w, d: s("score", "--protocol", "amass-spl", "--pred", w.preds, "--fid-classifier", d / "c.pth"),
        "--fid-classifier",
        "predicts one future a window and takes no such option",
    ),
    *usage(
        "score",
        {
            "no-pred": (["score", "--protocol", "amass-spl"], "--pred", "arguments are required"),
            "protocol": (["score", "--protocol", "nope", "--pred", "PREDS"], "nope", "unknown protocol"),
            "rep": (
                ["score", "--protocol", "amass-spl", "--pred", "PREDS", "--rep", "euler"],
                "euler",
                "unknown representation",
            ),
            "skeleton": (
                ["score", "--protocol", "amass-spl", "--pred", "PREDS", "--skeleton", "robot"],
                "robot",
                "unknown skeleton",
            ),
            "missing-file": (["score", "--protocol", "amass-spl", "--pred", "MISSING"], "missing.npz", "no such file"),
            "json-empty": (["score", "--protocol", "amass-spl", "--pred", "PREDS", "--json="], "--json", "is empty"),
            "threads": (
                ["score", "--protocol", "amass-spl", "--pred", "PREDS", "--threads", "0"],
                "--threads",
                "at least 1",
            ),
            "threads-superscript": (
                ["score", "--protocol", "amass-spl", "--pred", "PREDS", "--threads", "²"],
                "--threads",
                "expected an integer",
            ),
            "threads-twenty-digits": (
                ["score", "--protocol", "amass-spl", "--pred", "PREDS", "--threads", "9" * 20],
                f"--threads {'9' * 20}",
                "more torch threads than the",
            ),
            "threads-hundred-thousand": (
                ["score", "--protocol", "amass-spl", "--pred", "PREDS", "--threads", "100000"],
                "--threads 100000",
                "more torch threads than the",
            ),
        },
    ),
]


@pytest.mark.parametrize("case", CASES, ids=lambda c: c.id)
def test_bad_input(case, check_bad_input):
    check_bad_input(case)
