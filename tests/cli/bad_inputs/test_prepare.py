"""``posecast prepare``: bad outputs, damaged AMASS, BVH and text files, split lists, bad numbers and arguments."""

from __future__ import annotations

import os
import pickle
import shutil

import numpy as np
import pytest

from .kit import (
    Case,
    amass_cases,
    bad_predictions,
    binary_text,
    bvh_cases,
    copy_of,
    existing,
    folder,
    folder_output_cases,
    humaneva_chunks,
    numbers,
    output_is_input_case,
    positions_npz,
    s,
    usage,
    write,
)


def _amass_npz(kind):
    """An AMASS folder whose one file is an unreadable npz (empty, truncated, not a zip)."""

    def setup(w, d):
        path = bad_predictions(kind)(w, d)
        target = d / "raw" / "train" / "A" / "x_poses.npz"
        target.parent.mkdir(parents=True)
        shutil.move(path, target)

    return setup


class _RunsCode:
    def __reduce__(self):
        return os.system, ("echo ran",)


def _nested(depth: int) -> list:
    """A (1, …, 1, 72) pose list ``depth`` levels deep: more axes than numpy's 64."""
    poses = [[0.0] * 72]
    for _ in range(depth):
        poses = [poses]
    return poses


def _3dpw_pickle(content):
    """A 3DPW folder whose one test file pickles ``content``."""
    return lambda w, d: write(d / "raw" / "test" / "seq.pkl", pickle.dumps(content, protocol=2))


def _humaneva(data):
    """A folder holding ``data_3d_humaneva15.npz`` whose ``positions_3d`` pickles ``data``."""
    return lambda w, d: positions_npz(d / "raw" / "data_3d_humaneva15.npz", data)


def _humaneva_case(kind: str, reason: str, setup, where: str = "data_3d_humaneva15.npz") -> Case:
    return Case(
        f"prepare-humaneva-{kind}",
        lambda w, d: s("prepare", "humaneva", "--raw", d / "raw", "--out", d / "store", "--no-progress"),
        where,
        reason,
        setup=setup,
    )


#: the text formats: (dataset, file in its raw layout, columns a frame)
TEXT_FORMATS = (("h36m", "S1/walking_1.txt", 99), ("cmu", "train/walking/walking_1.txt", 117))

#: kind → (make the split lists in d, what the line names, the problem)
SPLIT_DAMAGE = {
    "binary": (
        lambda d: write(d / "splits" / "training_fnames.txt", os.urandom(100) + b"\xff"),
        "training_fnames.txt",
        "not a text file",
    ),
    "empty": (lambda d: write(d / "splits" / "training_fnames.txt", "\n# nothing\n"), "splits", "name no files"),
    "none": (lambda d: folder(d / "splits"), "splits", "no split lists"),
    "unmatched": (
        lambda d: write(d / "splits" / "training_fnames.txt", "CMU/other/x_poses.npz\n"),
        "splits",
        "matches no entry",
    ),
}


CASES = [
    Case(
        "prepare-include-not-cmu",
        lambda w, d: s("prepare", "amass", "--raw", w.amass, "--out", d / "store", "--include", "walking_extra"),
        "--include",
        "is for cmu only",
    ),
    *folder_output_cases("prepare", lambda w, o: s("prepare", "amass", "--raw", w.amass, "--out", o, "--no-progress")),
    Case(
        "prepare-disk-full-keeps-old-store",
        lambda w, d: s("prepare", "amass", "--raw", w.amass, "--out", d / "store"),
        "store",
        "No space left on device",
        setup=lambda w, d: shutil.copytree(w.store, d / "store"),
        disk_full=True,
    ),
    output_is_input_case(
        "prepare",
        lambda w, d: s("prepare", "amass", "--raw", d / "raw", "--out", d / "raw"),
        copy_of("amass", "raw"),
        "raw",
    ),
    *amass_cases(
        "prepare", lambda w, d: s("prepare", "amass", "--raw", d / "raw", "--out", d / "store", "--no-progress")
    ),
    *(
        Case(
            f"prepare-amass-npz-{kind}",
            lambda w, d: s("prepare", "amass", "--raw", d / "raw", "--out", d / "store"),
            "x_poses.npz",
            "cannot read npz archive",
            setup=_amass_npz(kind),
        )
        for kind in ("empty", "truncated", "not-zip")
    ),
    Case(
        "prepare-3dpw-pickle-runs-code",
        lambda w, d: s("prepare", "3dpw", "--raw", d / "raw", "--out", d / "store"),
        "seq.pkl",
        "refused to load: the pickle names posix.system",
        setup=_3dpw_pickle({"poses_60Hz": [_RunsCode()]}),
    ),
    *(
        Case(
            f"prepare-3dpw-poses-{kind}",
            lambda w, d: s("prepare", "3dpw", "--raw", d / "raw", "--out", d / "store"),
            "seq.pkl: 'poses_60Hz'[0]",
            "is not a (T, 72) array of numbers",
            setup=_3dpw_pickle({"poses_60Hz": [poses]}),
        )
        for kind, poses in (("nested-deeper-than-numpy", _nested(70)), ("ragged", [[0.0] * 72, [0.0] * 3]))
    ),
    Case(
        "prepare-3dpw-no-poses",
        lambda w, d: s("prepare", "3dpw", "--raw", d / "raw", "--out", d / "store"),
        "seq.pkl",
        "expected a dict with 'poses_60Hz'",
        setup=_3dpw_pickle({"poses": []}),
    ),
    _humaneva_case("no-file", "no data_3d_humaneva15.npz in this folder", lambda w, d: folder(d / "raw"), "raw"),
    Case(
        "prepare-humaneva-missing",
        lambda w, d: s("prepare", "humaneva", "--raw", d / "gone.npz", "--out", d / "store"),
        "gone.npz",
        "no such file or folder",
    ),
    _humaneva_case(
        "not-npz", "not a readable .npz archive", lambda w, d: write(d / "raw" / "data_3d_humaneva15.npz", "x")
    ),
    _humaneva_case(
        "no-positions-3d",
        "no array 'positions_3d' in the archive",
        lambda w, d: np.savez(folder(d / "raw") / "data_3d_humaneva15.npz", positions_2d=np.zeros(3)),
    ),
    _humaneva_case(
        "plain-numbers",
        "holds a float64 array",
        lambda w, d: np.savez(folder(d / "raw") / "data_3d_humaneva15.npz", positions_3d=np.zeros((4, 15, 3))),
    ),
    _humaneva_case(
        "pickle-runs-code",
        "refused to load: the pickle names posix.system",
        _humaneva({"Train/S1": {"Walking 1 chunk0": _RunsCode()}}),
    ),
    _humaneva_case(
        "wrong-shape",
        "expected a float array (t, 15, 3), got float32 (90, 17, 3)",
        _humaneva(humaneva_chunks(joints=17)),
    ),
    _humaneva_case("nan", "non-finite values (NaN/Inf)", _humaneva(humaneva_chunks(value=np.nan))),
    _humaneva_case("not-a-dict", "must pickle a non-empty dict", _humaneva([1, 2, 3])),
    Case(
        "prepare-amass-3d-set-in-two-splits",
        lambda w, d: s(
            "prepare", "amass-3d", "--raw", w.amass, "--out", d / "s", "--train-sets", "A", "--test-sets", "A"
        ),
        "'A'",
        "listed for both train and test",
    ),
    Case(
        "prepare-amass-splits-and-sets",
        lambda w, d: s(
            "prepare", "amass", "--raw", w.amass, "--out", d / "s", "--splits", d / "splits", "--test-sets", "test"
        ),
        "--splits and --test-sets",
        "both assign the splits",
        setup=lambda w, d: write(d / "splits" / "test_fnames.txt", "test/A/a_2_poses.npz\n"),
    ),
    Case(
        "prepare-amass-set-in-two-splits",
        lambda w, d: s(
            "prepare", "amass", "--raw", w.amass, "--out", d / "s", "--train-sets", "train,test", "--test-sets", "test"
        ),
        "'test'",
        "listed for both train and test",
    ),
    Case(
        "prepare-amass-no-listed-set",
        lambda w, d: s("prepare", "amass", "--raw", w.amass, "--out", d / "s", "--train-sets", "Nope"),
        "amass",
        "match no split list entry",
    ),
    Case(
        "prepare-h36m-sets",
        lambda w, d: s("prepare", "h36m", "--raw", w.amass, "--out", d / "s", "--train-sets", "train"),
        "--train-sets",
        "is for amass and amass-3d only",
    ),
    Case(
        "prepare-amass-3d-no-listed-set",
        lambda w, d: s("prepare", "amass-3d", "--raw", w.amass, "--out", d / "s", "--test-sets", "Nope"),
        "amass",
        "match no split list entry",
    ),
    *bvh_cases("prepare", lambda w, d: s("prepare", "bvh", "--raw", d / "raw", "--out", d / "store", "--no-progress")),
    *(
        case
        for dataset, path, columns in TEXT_FORMATS
        for case in (
            Case(
                f"prepare-{dataset}-binary-text",
                lambda w, d, ds=dataset: s("prepare", ds, "--raw", d / "raw", "--out", d / "store"),
                "walking_1.txt",
                "malformed text table",
                setup=binary_text(path),
            ),
            Case(
                f"prepare-{dataset}-ragged-text",
                lambda w, d, ds=dataset: s("prepare", ds, "--raw", d / "raw", "--out", d / "store"),
                "walking_1.txt",
                "malformed text table",
                setup=lambda w, d, p=path, c=columns: write(d / "raw" / p, "0," * c + "\n1,2\n"),
            ),
        )
    ),
    *numbers(
        [
            (
                "prepare-bvh-fps-zero",
                lambda w, d: s("prepare", "bvh", "--raw", w.root, "--out", d / "s", "--fps", "0"),
                "--fps",
                "must be positive",
            ),
            (
                "prepare-bvh-fps-nan",
                lambda w, d: s("prepare", "bvh", "--raw", w.root, "--out", d / "s", "--fps", "nan"),
                "--fps",
                "expected a finite number",
            ),
            (
                "prepare-bvh-fps-negative",
                lambda w, d: s("prepare", "bvh", "--raw", w.root, "--out", d / "s", "--fps=-60"),
                "--fps",
                "must be positive",
            ),
            (
                "prepare-amass-source-fps-zero",
                lambda w, d: s("prepare", "amass", "--raw", w.amass, "--out", d / "s", "--source-fps", "0"),
                "--source-fps",
                "must be positive",
            ),
            (
                "prepare-amass-source-fps-huge",
                lambda w, d: s("prepare", "amass", "--raw", w.amass, "--out", d / "s", "--source-fps", "1e12"),
                "--source-fps 1e+12",
                "capture systems record at 1-10000 Hz",
            ),
        ]
    ),
    *(
        Case(
            f"prepare-{dataset}-splits-{kind}",
            lambda w, d, r=raw, ds=dataset: s(
                "prepare", ds, "--raw", getattr(w, r), "--out", d / "store", "--splits", d / "splits"
            ),
            where,
            reason,
            setup=lambda w, d, m=make: m(d),
        )
        for kind, (make, where, reason) in SPLIT_DAMAGE.items()
        for dataset, raw in (("amass", "amass"), ("bvh", "root"))
    ),
    *numbers(
        [
            (
                "prepare-amass-splits-missing",
                lambda w, d: s("prepare", "amass", "--raw", w.amass, "--out", d / "s", "--splits", d / "nope"),
                "nope",
                "split folder not found",
            ),
            (
                "prepare-raw-missing",
                lambda w, d: s("prepare", "h36m", "--raw", d / "nothing", "--out", d / "s"),
                "nothing",
                "raw data folder not found",
            ),
            (
                "prepare-raw-empty",
                lambda w, d: s("prepare", "cmu", "--raw", folder(d / "raw"), "--out", d / "s"),
                "raw",
                "no motion files",
            ),
            (
                "prepare-unknown-dataset",
                lambda w, d: s("prepare", "mocapx", "--raw", w.amass, "--out", d / "s"),
                "mocapx",
                "unknown dataset",
            ),
        ]
    ),
    Case(
        "prepare-over-a-foreign-folder",
        lambda w, d: s("prepare", "amass", "--raw", w.amass, "--out", d / "mine"),
        "mine",
        "not a posecast store",
        setup=lambda w, d: existing(d / "mine", "notes.txt"),
    ),
    *usage(
        "prepare",
        {
            "raw-empty-string": (["prepare", "amass", "--raw=", "--out", "OUT.png"], "--raw", "is empty"),
            "raw-a-file": (["prepare", "amass", "--raw", "PREDS", "--out", "NEWRUN"], "preds.npz", "folder not found"),
        },
    ),
]


@pytest.mark.parametrize("case", CASES, ids=lambda c: c.id)
def test_bad_input(case, check_bad_input):
    check_bad_input(case)
