"""Every command × every kind of bad input: exit code 2, one stderr line naming the file or argument,
no traceback, and nothing already on disk changed (no file written, replaced, removed or left behind).

Each case is (id, argv, setup, expected): ``setup(w, d)`` makes the bad input in the case's own
folder ``d`` (``w`` holds good inputs shared by all cases, built once: a store, a trained run, a
predictions file, a BVH file, an AMASS folder, a result JSON); ``argv(w, d)`` is the command line;
``expected`` a substring of the one error line. Commands run in-process through
``posecast.cli.main`` (the same code path as the ``posecast`` script, minus the interpreter start).
"""

from __future__ import annotations

import errno
import hashlib
import json
import os
import shutil
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
import torch

from posecast.cli import main
from posecast.data.formats.bvh import write_bvh
from posecast.data.synthetic import generate, write_synthetic_store

TINY = [
    "model.hidden=16",
    "model.embed=8",
    "model.spl_hidden=4",
    "train.max_steps=4",
    "train.validate_every=2",
    "train.checkpoint_every=2",
    "train.device=cpu",
]
FAST = [*TINY[:-4], "train.max_steps=2", "train.validate_every=2", "train.checkpoint_every=2", "train.device=cpu"]


# --------------------------------------------------------------------------- the good inputs


def _rotmats(n: int, t: int, joints: int = 15, *, seed: int = 0) -> np.ndarray:
    from posecast.rotations import expmap_to_rotmat

    rng = np.random.default_rng(seed)
    rot = expmap_to_rotmat(torch.as_tensor(rng.normal(scale=0.3, size=(n, t, joints, 3))))
    return rot.reshape(n, t, joints * 9).numpy()


@pytest.fixture(scope="module")
def w(tmp_path_factory):
    root = tmp_path_factory.mktemp("good")
    store = root / "store"
    write_synthetic_store(store, num_sequences=12, seed=0, length=200)
    run = root / "run"
    assert (
        main(
            ["train", "synthetic/rnn-spl", *TINY, "--data", str(store), "--out", str(run), "--no-progress", "--no-eval"]
        )
        == 0
    )
    preds = root / "preds.npz"
    np.savez(preds, pred=_rotmats(2, 6), target=_rotmats(2, 6, seed=1), seed=_rotmats(2, 4, seed=2))
    motion = generate(1, seed=0, length=40)[0]
    bvh = write_bvh(root / "walk.bvh", motion.expmap, skeleton="smpl", fps=60)
    amass = root / "amass"
    rng = np.random.default_rng(0)
    for split, k in (("train", 0), ("train", 1), ("test", 2)):
        (amass / split / "A").mkdir(parents=True, exist_ok=True)
        np.savez(
            amass / split / "A" / f"a_{k}_poses.npz",
            poses=rng.normal(scale=0.2, size=(400, 156)),
            trans=np.zeros((400, 3)),
            mocap_framerate=np.array(120.0),
            betas=np.zeros(16),
            gender="female",
        )
    bvh_raw = root / "bvh_raw"
    for i, split in enumerate(["train", "train", "validation", "test"]):
        (bvh_raw / split).mkdir(parents=True, exist_ok=True)
        write_bvh(bvh_raw / split / f"m{i}.bvh", generate(1, seed=i, length=300)[0].expmap, skeleton="smpl", fps=60)
    bvh_store = root / "bvh_store"
    assert main(["prepare", "bvh", "--raw", str(bvh_raw), "--out", str(bvh_store), "--no-progress"]) == 0
    result = root / "result.json"
    assert (
        main(["baseline", "zero-velocity", "--protocol", "amass-spl", "--data", str(store), "--json", str(result)]) == 0
    )
    return SimpleNamespace(
        root=root,
        store=store,
        run=run,
        ckpt=run / "checkpoints" / "best.pt",
        last=run / "checkpoints" / "last.pt",
        preds=preds,
        bvh=bvh,
        amass=amass,
        result=result,
        bvh_store=bvh_store,
    )


# --------------------------------------------------------------------------- bad-input makers


def _write(path: Path, data: bytes | str) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_bytes(data.encode() if isinstance(data, str) else data)
    return path


def _blocker(d: Path) -> Path:
    """A plain file where a folder must be."""
    return _write(d / "blocker", "a file, not a folder\n")


def _folder(path: Path) -> Path:
    path.mkdir(parents=True, exist_ok=True)
    return path


def _evil_pickle(path: Path, marker: Path) -> Path:
    class Evil:
        def __reduce__(self):
            return (os.system, (f"touch {marker}",))

    torch.save({"format": "posecast-checkpoint-1", "forecaster": Evil(), "model": {}}, path)
    return path


def _wrong_shapes(w, path: Path) -> Path:
    ckpt = torch.load(w.ckpt, weights_only=True)
    key = next(k for k, v in ckpt["model"].items() if v.dim() == 2)
    ckpt["model"][key] = torch.zeros(3, 3)
    torch.save(ckpt, path)
    return path


def _truncated(src: Path, path: Path) -> Path:
    data = src.read_bytes()
    return _write(path, data[: len(data) // 2])


def _bad_checkpoint(kind: str) -> Callable:
    def make(w, d):
        path = d / "bad.pt"
        if kind == "empty":
            _write(path, b"")
        elif kind == "truncated":
            _truncated(w.ckpt, path)
        elif kind == "garbage":
            _write(path, os.urandom(4096))
        elif kind == "text":
            _write(path, "model: rnn\n")
        elif kind == "tensor":
            torch.save(torch.zeros(3), path)
        elif kind == "no-format":
            torch.save({"model": {}, "forecaster": {}}, path)
        elif kind == "other-format":
            ckpt = torch.load(w.ckpt, weights_only=True)
            torch.save({**ckpt, "format": "someone-else-2"}, path)
        elif kind == "wrong-shapes":
            _wrong_shapes(w, path)
        elif kind == "code":
            _evil_pickle(path, d / "pwned")
        elif kind == "missing-entries":
            ckpt = torch.load(w.ckpt, weights_only=True)
            del ckpt["forecaster"]["normalizer"]
            torch.save(ckpt, path)
        elif kind == "folder":
            _folder(path)
        return path

    return make


CHECKPOINT_DAMAGE = {
    "empty": "empty file",
    "truncated": "bad.pt",
    "garbage": "bad.pt",
    "text": "bad.pt",
    "tensor": "not a posecast checkpoint",
    "no-format": "format None",
    "other-format": "someone-else-2",
    "wrong-shapes": "bad.pt: damaged checkpoint",
    "code": "bad.pt",
    "missing-entries": "bad.pt: damaged checkpoint",
    "folder": "bad.pt",
}


def _bad_predictions(kind: str) -> Callable:
    def make(w, d):
        path = d / "bad.npz"
        good = {"pred": _rotmats(2, 6), "target": _rotmats(2, 6, seed=1)}
        if kind == "empty":
            _write(path, b"")
        elif kind == "truncated":
            _truncated(w.preds, path)
        elif kind == "not-zip":
            _write(path, "pred,target\n1,2\n")
        elif kind == "npy":
            with open(path, "wb") as f:
                np.save(f, good["pred"])
        elif kind == "object":
            np.savez(path, pred=np.array([good["pred"][0], None], dtype=object), target=good["target"])
        elif kind == "string":
            np.savez(path, pred=np.full((2, 6, 135), "x"), target=good["target"])
        elif kind == "integer":
            np.savez(path, pred=good["pred"].round().astype(np.int64), target=good["target"].round().astype(np.int64))
        elif kind == "nan":
            bad = good["pred"].copy()
            bad[0, 0, 0] = np.nan
            np.savez(path, pred=bad, target=good["target"])
        elif kind == "shape":
            np.savez(path, pred=good["pred"][..., :100], target=good["target"][..., :100])
        elif kind == "no-target":
            np.savez(path, pred=good["pred"])
        elif kind == "not-rotations":
            np.savez(path, pred=good["pred"], target=good["target"] * 3.0)
        elif kind == "folder":
            _folder(path)
        return path

    return make


PREDICTION_DAMAGE = {
    "empty": "bad.npz",
    "truncated": "bad.npz",
    "not-zip": "bad.npz",
    "npy": "bad.npz",
    "object": "bad.npz",
    "string": "bad.npz",
    "integer": "int64",
    "nan": "NaN",
    "shape": "values a frame",
    "folder": "bad.npz",
}


def _amass_file(d: Path, **fields) -> Path:
    path = d / "raw" / "train" / "A" / "bad_poses.npz"
    path.parent.mkdir(parents=True, exist_ok=True)
    base = {"poses": np.zeros((400, 156)), "mocap_framerate": np.array(120.0), "betas": np.zeros(16)}
    base.update(fields)
    np.savez(path, **{k: v for k, v in base.items() if v is not None})
    return path


AMASS_DAMAGE = {
    "framerate-string": ({"mocap_framerate": np.array("fast")}, "mocap_framerate"),
    "framerate-2d": ({"mocap_framerate": np.ones((2, 2))}, "mocap_framerate"),
    "framerate-zero": ({"mocap_framerate": np.array(0.0)}, "frame rate"),
    "betas-string": ({"betas": np.array(["tall", "thin"])}, "betas"),
    "poses-string": ({"poses": np.full((400, 156), "0")}, "poses"),
    "poses-integer": ({"poses": np.zeros((400, 156), np.int64)}, "poses"),
    "poses-object": ({"poses": np.array([np.zeros(3), None], dtype=object)}, "bad_poses.npz"),
    "poses-nan": ({"poses": np.full((400, 156), np.nan)}, "non-finite"),
    "poses-1d": ({"poses": np.zeros(156)}, "poses"),
    "trans-string": ({"trans": np.full((400, 3), "a")}, "trans"),
    "trans-shape": ({"trans": np.zeros((3, 400))}, "trans"),
    "gender-number": ({"gender": np.array(3.0)}, "gender"),
}


def _deep_bvh(path: Path, depth: int = 5000) -> Path:
    lines = [
        "HIERARCHY",
        "ROOT j0",
        "{",
        "OFFSET 0 0 0",
        "CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation",
    ]
    for k in range(1, depth):
        lines += [f"JOINT j{k}", "{", "OFFSET 0 1 0", "CHANNELS 3 Zrotation Xrotation Yrotation"]
    lines += ["}"] * depth
    lines += ["MOTION", "Frames: 1", "Frame Time: 0.0166667", " ".join(["0"] * (3 + 3 * depth))]
    return _write(path, "\n".join(lines) + "\n")


def _duplicate_bvh(w, path: Path) -> Path:
    text = w.bvh.read_text()
    names = [line.split()[1] for line in text.splitlines() if line.strip().startswith("JOINT ")]
    return _write(path, text.replace(f"JOINT {names[1]}\n", f"JOINT {names[0]}\n", 1))


def _bad_bvh(kind: str) -> Callable:
    def make(w, d):
        path = d / "raw" / "bad.bvh"
        if kind == "deep":
            _deep_bvh(path)
        elif kind == "duplicate":
            _duplicate_bvh(w, path)
        elif kind == "binary":
            _write(path, b"\x89PNG\r\n\x1a\n\xff\xfe" + os.urandom(200))
        elif kind == "empty":
            _write(path, b"")
        elif kind == "truncated":
            _truncated(w.bvh, path)
        return path

    return make


BVH_DAMAGE = {
    "deep": "levels deep",
    "duplicate": "occurs twice",
    "binary": "bad.bvh",
    "empty": "bad.bvh",
    "truncated": "bad.bvh",
}


def _damaged_store(kind: str) -> Callable:
    def make(w, d):
        store = d / "store"
        shutil.copytree(w.store, store)
        index_file = store / "index.json"
        index = json.loads(index_file.read_text())
        poses = np.load(store / "poses.npy")
        if kind == "index-list":
            index = [index]
        elif kind == "no-sequences":
            del index["sequences"]
        elif kind == "start-string":
            index["sequences"][0]["start"] = "0"
        elif kind == "negative-start":
            index["sequences"][1]["start"] = -5
        elif kind == "beyond-end":
            index["sequences"][-1]["length"] += 1000
        elif kind == "unknown-field":
            index["sequences"][0]["colour"] = "red"
        elif kind == "fps-string":
            index["fps"] = "sixty"
        elif kind == "records-not-objects":
            index["sequences"] = [1, 2, 3]
        elif kind == "bad-split":
            index["sequences"][0]["split"] = "holdout"
        elif kind == "integer-poses":
            np.save(store / "poses.npy", poses.astype(np.int32))
        elif kind == "nan-poses":
            poses[7, 3, 1] = np.nan
            np.save(store / "poses.npy", poses)
        elif kind == "truncated-poses":
            _truncated(w.store / "poses.npy", store / "poses.npy")
        elif kind == "binary-index":
            _write(index_file, os.urandom(64) + b"\xff")
            return store
        elif kind == "no-index":
            index_file.unlink()
            return store
        index_file.write_text(json.dumps(index))
        return store

    return make


STORE_DAMAGE = {
    "index-list": "not a store index",
    "no-sequences": "'sequences'",
    "start-string": "start and length",
    "negative-start": "outside",
    "beyond-end": "outside",
    "unknown-field": "colour",
    "fps-string": "'fps'",
    "records-not-objects": "sequence 0",
    "bad-split": "holdout",
    "integer-poses": "int32",
    "nan-poses": "NaN",
    "truncated-poses": "poses.npy",
    "binary-index": "index.json",
    "no-index": "store",
}


# --------------------------------------------------------------------------- the table


@dataclass(frozen=True)
class Case:
    id: str
    argv: Callable  # (w, d) -> list[str]
    expected: str
    setup: Callable | None = None  # (w, d) -> anything; makes the bad input in d
    disk_full: bool = False  # every write of the command fails with ENOSPC


def _s(*parts) -> list[str]:
    return [str(p) for p in parts]


def _existing(d: Path, name: str) -> Path:
    """An output that exists before the command runs (it must come out byte-identical)."""
    return _write(d / name, f"old {name}\n")


def _cases() -> list[Case]:
    cases: list[Case] = []
    add = cases.append

    # ---- A1. outputs that cannot be written: every command with --out / --json
    file_outputs = {
        "score": lambda w, o: _s("score", "--protocol", "amass-spl", "--pred", w.preds, "--json", o),
        "baseline": lambda w, o: _s(
            "baseline", "zero-velocity", "--protocol", "amass-spl", "--data", w.store, "--json", o
        ),
        "evaluate": lambda w, o: _s("evaluate", w.ckpt, "--protocol", "amass-spl", "--data", w.store, "--json", o),
        "render": lambda w, o: _s("render", w.preds, "--skeleton", "smpl", "--out", o),
        "export": lambda w, o: _s("export", "bvh", w.bvh, "--out", o),
        "export-ckpt": lambda w, o: _s(
            "export", "bvh", "--checkpoint", w.run, "--protocol", "amass-spl", "--data", w.store, "--out", o
        ),
    }
    suffix = {
        "score": ".json",
        "baseline": ".json",
        "evaluate": ".json",
        "render": ".png",
        "export": ".bvh",
        "export-ckpt": ".bvh",
    }
    for name, argv in file_outputs.items():
        out = f"out{suffix[name]}"
        add(
            Case(
                f"{name}-out-under-a-file",
                lambda w, d, a=argv, o=out: a(w, d / "blocker" / o),
                "is a file, not a folder",
                setup=lambda w, d: _blocker(d),
            )
        )
        add(
            Case(
                f"{name}-out-is-a-folder",
                lambda w, d, a=argv, o=out: a(w, d / o),
                "is a folder",
                setup=lambda w, d, o=out: _folder(d / o),
            )
        )
        add(Case(f"{name}-out-read-only", lambda w, d, a=argv, o=out: a(w, Path("/sys") / o), "/sys"))
        add(
            Case(
                f"{name}-disk-full",
                lambda w, d, a=argv, o=out: a(w, d / o),
                "No space left on device",
                setup=lambda w, d, o=out: _existing(d, o),
                disk_full=True,
            )
        )

    folder_outputs = {
        "prepare": lambda w, o: _s("prepare", "amass", "--raw", w.amass, "--out", o, "--no-progress"),
        "train": lambda w, o: _s(
            "train", "synthetic/rnn-spl", *FAST, "--data", w.store, "--out", o, "--no-progress", "--no-eval"
        ),
        "report": lambda w, o: _s("report", w.result, "--out", o),
        "demo": lambda w, o: _s("demo", "--out", o, "--steps", "1", "--no-progress"),
    }
    for name, argv in folder_outputs.items():
        add(
            Case(
                f"{name}-out-under-a-file",
                lambda w, d, a=argv: a(w, d / "blocker" / "out"),
                "is a file, not a folder",
                setup=lambda w, d: _blocker(d),
            )
        )
        add(
            Case(
                f"{name}-out-is-a-file",
                lambda w, d, a=argv: a(w, d / "out"),
                "must be a folder",
                setup=lambda w, d: _existing(d, "out"),
            )
        )
        add(Case(f"{name}-out-read-only", lambda w, d, a=argv: a(w, Path("/sys/posecast-out")), "/sys"))
    for name in ("prepare", "train", "report"):
        add(
            Case(
                f"{name}-disk-full",
                lambda w, d, a=folder_outputs[name]: a(w, d / "out"),
                "No space left on device",
                disk_full=True,
            )
        )
    add(
        Case(
            "prepare-disk-full-keeps-old-store",
            lambda w, d: _s("prepare", "amass", "--raw", w.amass, "--out", d / "store"),
            "No space left on device",
            setup=lambda w, d: shutil.copytree(w.store, d / "store"),
            disk_full=True,
        )
    )

    # ---- A1. an output that is one of the command's inputs
    def copy_of(attr, name):
        return lambda w, d: (
            shutil.copy(getattr(w, attr), d / name)
            if getattr(w, attr).is_file()
            else shutil.copytree(getattr(w, attr), d / name)
        )

    same = {
        "score": (
            lambda w, d: _s("score", "--protocol", "amass-spl", "--pred", d / "p.npz", "--json", d / "p.npz"),
            copy_of("preds", "p.npz"),
        ),
        "export": (lambda w, d: _s("export", "bvh", d / "w.bvh", "--out", d / "w.bvh"), copy_of("bvh", "w.bvh")),
        "render": (
            lambda w, d: _s("render", d / "p.npz", "--skeleton", "smpl", "--out", d / "p.npz"),
            copy_of("preds", "p.npz"),
        ),
        "prepare": (
            lambda w, d: _s("prepare", "amass", "--raw", d / "raw", "--out", d / "raw"),
            copy_of("amass", "raw"),
        ),
        "train": (
            lambda w, d: _s("train", "synthetic/rnn-spl", *FAST, "--data", d / "s", "--out", d / "s"),
            copy_of("store", "s"),
        ),
        "evaluate": (
            lambda w, d: _s("evaluate", d / "c.pt", "--protocol", "amass-spl", "--data", w.store, "--json", d / "c.pt"),
            copy_of("ckpt", "c.pt"),
        ),
    }
    for name, (argv, setup) in same.items():
        add(Case(f"{name}-output-is-its-input", argv, "names an input of this command", setup=setup))

    def imported_run(w, d):  # a run folder with weights but nothing to resume (e.g. made by `posecast import`)
        _folder(d / "run" / "checkpoints")
        shutil.copy(w.ckpt, d / "run" / "checkpoints" / "best.pt")
        _write(d / "run" / "log.jsonl", '{"step": 1}\n')

    for blocked, expected in (
        ("checkpoints", "must be a folder"),
        ("eval", "must be a folder"),
        ("log.jsonl", "must be a file"),
        ("config.yaml", "must be a file"),
    ):

        def block(w, d, b=blocked):
            _folder(d / "run")
            if b.endswith((".jsonl", ".yaml")):
                _folder(d / "run" / b)
            else:
                _write(d / "run" / b, "a file\n")

        add(
            Case(
                f"train-run-folder-{blocked}-blocked",
                lambda w, d: _s(
                    "train", "synthetic/rnn-spl", *FAST, "--data", w.store, "--out", d / "run", "--no-progress"
                ),
                expected,
                setup=block,
            )
        )
    add(
        Case(
            "train-into-a-folder-with-weights",
            lambda w, d: _s("train", "synthetic/rnn-spl", *FAST, "--data", w.store, "--out", d / "run"),
            "no last.pt to resume",
            setup=imported_run,
        )
    )

    # ---- A2. damaged checkpoints: evaluate, render, export, train --resume
    ckpt_commands = {
        "evaluate": lambda w, d, c: _s(
            "evaluate", c, "--protocol", "amass-spl", "--data", w.store, "--json", _existing(d, "out.json")
        ),
        "render": lambda w, d, c: _s(
            "render", "--checkpoint", c, "--protocol", "amass-spl", "--data", w.store, "--out", _existing(d, "out.png")
        ),
        "export": lambda w, d, c: _s(
            "export",
            "bvh",
            "--checkpoint",
            c,
            "--protocol",
            "amass-spl",
            "--data",
            w.store,
            "--out",
            _existing(d, "out.bvh"),
        ),
    }
    for command, argv in ckpt_commands.items():
        for kind, expected in CHECKPOINT_DAMAGE.items():
            add(
                Case(
                    f"{command}-checkpoint-{kind}",
                    lambda w, d, a=argv: a(w, d, d / "bad.pt"),
                    expected,
                    setup=_bad_checkpoint(kind),
                )
            )
        add(
            Case(
                f"{command}-run-folder-without-checkpoints",
                lambda w, d, a=argv: a(w, d, _folder(d / "run")),
                "no checkpoints/best.pt",
            )
        )

    def resume_with(kind):
        def setup(w, d):
            run = d / "run"
            shutil.copytree(w.run, run)
            bad = _bad_checkpoint(kind)(w, d)
            (run / "checkpoints" / "last.pt").unlink()
            if bad.is_dir():
                (run / "checkpoints" / "last.pt").mkdir()
            else:
                shutil.move(bad, run / "checkpoints" / "last.pt")

        return setup

    for kind, expected in CHECKPOINT_DAMAGE.items():
        if kind in ("folder",):
            expected = "nothing to resume"
        elif kind not in ("tensor", "no-format", "other-format", "empty"):
            expected = "last.pt"
        add(
            Case(
                f"train-resume-checkpoint-{kind}",
                lambda w, d: _s("train", "--resume", d / "run", "--no-progress", "--no-eval"),
                expected,
                setup=resume_with(kind),
            )
        )

    def best_as_last(w, d):  # a valid checkpoint without training state
        run = d / "run"
        shutil.copytree(w.run, run)
        shutil.copy(run / "checkpoints" / "best.pt", run / "checkpoints" / "last.pt")

    add(
        Case(
            "train-resume-best-as-last",
            lambda w, d: _s("train", "--resume", d / "run", "--no-progress", "--no-eval"),
            "not a resumable training checkpoint",
            setup=best_as_last,
        )
    )

    # ---- A3. damaged prediction files: score, render, export
    pred_commands = {
        "score": lambda w, d, p: _s(
            "score", "--protocol", "amass-spl", "--pred", p, "--json", _existing(d, "out.json")
        ),
        "render": lambda w, d, p: _s("render", p, "--skeleton", "smpl", "--out", _existing(d, "out.png")),
        "export": lambda w, d, p: _s("export", "bvh", p, "--skeleton", "smpl", "--out", _existing(d, "out.bvh")),
    }
    for command, argv in pred_commands.items():
        for kind, expected in PREDICTION_DAMAGE.items():
            if command != "score" and kind in ("object", "npy", "not-zip", "empty", "truncated"):
                expected = "bad.npz"
            add(
                Case(
                    f"{command}-predictions-{kind}",
                    lambda w, d, a=argv: a(w, d, d / "bad.npz"),
                    expected,
                    setup=_bad_predictions(kind),
                )
            )
    add(
        Case(
            "score-predictions-no-target",
            lambda w, d: pred_commands["score"](w, d, d / "bad.npz"),
            "missing array(s) target",
            setup=_bad_predictions("no-target"),
        )
    )
    add(
        Case(
            "score-target-not-rotations",
            lambda w, d: pred_commands["score"](w, d, d / "bad.npz"),
            "not made of rotation",
            setup=_bad_predictions("not-rotations"),
        )
    )
    add(
        Case(
            "export-target-not-rotations",
            lambda w, d: [*pred_commands["export"](w, d, d / "bad.npz"), "--track", "target"],
            "not made of rotation",
            setup=_bad_predictions("not-rotations"),
        )
    )
    add(
        Case(
            "render-target-not-rotations",
            lambda w, d: pred_commands["render"](w, d, d / "bad.npz"),
            "not made of rotation",
            setup=_bad_predictions("not-rotations"),
        )
    )
    add(
        Case(
            "score-actions-numbers",
            lambda w, d: pred_commands["score"](w, d, d / "bad.npz"),
            "actions",
            setup=lambda w, d: np.savez(
                d / "bad.npz", pred=_rotmats(2, 6), target=_rotmats(2, 6), actions=np.array([1.5, 2.5])
            ),
        )
    )

    # ---- A3. damaged dataset files: prepare amass, render and export of a motion file
    for kind, (fields, expected) in AMASS_DAMAGE.items():
        add(
            Case(
                f"prepare-amass-{kind}",
                lambda w, d: _s("prepare", "amass", "--raw", d / "raw", "--out", d / "store", "--no-progress"),
                expected,
                setup=lambda w, d, f=fields: _amass_file(d, **f),
            )
        )
        for command in ("render", "export"):
            out = "out.png" if command == "render" else "out.bvh"
            head = ["render"] if command == "render" else ["export", "bvh"]
            add(
                Case(
                    f"{command}-amass-{kind}",
                    lambda w, d, h=head, o=out: _s(
                        *h, d / "raw" / "train" / "A" / "bad_poses.npz", "--out", _existing(d, o)
                    ),
                    expected,
                    setup=lambda w, d, f=fields: _amass_file(d, **f),
                )
            )
    for kind in ("empty", "truncated", "not-zip"):

        def amass_npz(w, d, k=kind):
            path = _bad_predictions(k)(w, d)
            target = d / "raw" / "train" / "A" / "x_poses.npz"
            target.parent.mkdir(parents=True)
            shutil.move(path, target)

        add(
            Case(
                f"prepare-amass-npz-{kind}",
                lambda w, d: _s("prepare", "amass", "--raw", d / "raw", "--out", d / "store"),
                "x_poses.npz",
                setup=amass_npz,
            )
        )
    for kind, expected in BVH_DAMAGE.items():
        add(
            Case(
                f"prepare-bvh-{kind}",
                lambda w, d: _s("prepare", "bvh", "--raw", d / "raw", "--out", d / "store", "--no-progress"),
                expected,
                setup=_bad_bvh(kind),
            )
        )
        add(
            Case(
                f"render-bvh-{kind}",
                lambda w, d: _s("render", d / "raw" / "bad.bvh", "--out", _existing(d, "out.gif")),
                expected,
                setup=_bad_bvh(kind),
            )
        )
        add(
            Case(
                f"export-bvh-{kind}",
                lambda w, d: _s("export", "bvh", d / "raw" / "bad.bvh", "--out", _existing(d, "out.bvh")),
                expected,
                setup=_bad_bvh(kind),
            )
        )
    for dataset, columns in (("h36m", 99), ("cmu", 117)):
        folder = "S1/walking_1.txt" if dataset == "h36m" else "train/walking/walking_1.txt"
        add(
            Case(
                f"prepare-{dataset}-binary-text",
                lambda w, d, ds=dataset: _s("prepare", ds, "--raw", d / "raw", "--out", d / "store"),
                "walking_1.txt",
                setup=lambda w, d, f=folder: _write(d / "raw" / f, os.urandom(300) + b"\xff"),
            )
        )
        add(
            Case(
                f"prepare-{dataset}-ragged-text",
                lambda w, d, ds=dataset: _s("prepare", ds, "--raw", d / "raw", "--out", d / "store"),
                "walking_1.txt",
                setup=lambda w, d, f=folder, c=columns: _write(d / "raw" / f, "0," * c + "\n1,2\n"),
            )
        )
        add(
            Case(
                f"render-{dataset}-binary-text",
                lambda w, d: _s("render", d / "raw" / "x.txt", "--out", d / "o.png"),
                "x.txt",
                setup=lambda w, d: _write(d / "raw" / "x.txt", os.urandom(300) + b"\xff"),
            )
        )

    # ---- A4. damaged stores: train, evaluate, baseline, render, export
    store_commands = {
        "train": lambda w, d: _s(
            "train", "synthetic/rnn-spl", *FAST, "--data", d / "store", "--out", d / "newrun", "--no-progress"
        ),
        "evaluate": lambda w, d: _s(
            "evaluate", w.ckpt, "--protocol", "amass-spl", "--data", d / "store", "--json", _existing(d, "out.json")
        ),
        "baseline": lambda w, d: _s("baseline", "zero-velocity", "--protocol", "amass-spl", "--data", d / "store"),
        "render": lambda w, d: _s(
            "render", "--checkpoint", w.run, "--protocol", "amass-spl", "--data", d / "store", "--out", d / "o.gif"
        ),
        "export": lambda w, d: _s(
            "export",
            "bvh",
            "--checkpoint",
            w.run,
            "--protocol",
            "amass-spl",
            "--data",
            d / "store",
            "--out",
            d / "o.bvh",
        ),
    }
    for command, argv in store_commands.items():
        for kind, expected in STORE_DAMAGE.items():
            add(Case(f"{command}-store-{kind}", argv, expected, setup=_damaged_store(kind)))

    def damaged_spec(change):
        def setup(w, d):
            shutil.copytree(w.bvh_store, d / "store")
            index = json.loads((d / "store" / "index.json").read_text())
            change(index["skeleton_spec"], index)
            (d / "store" / "index.json").write_text(json.dumps(index))

        return setup

    specs = {
        "not-a-mapping": (lambda spec, index: index.update(skeleton_spec="x"), "skeleton definition"),
        "parent-cycle": (lambda spec, index: spec.update(parents=[1, 0, *spec["parents"][2:]]), "parent"),
        "parent-out-of-range": (lambda spec, index: spec["parents"].__setitem__(3, 999), "parent"),
        "offsets-short": (lambda spec, index: spec.update(offsets=spec["offsets"][:3]), "offsets"),
        "offsets-strings": (lambda spec, index: spec.update(offsets="abc"), "skeleton definition"),
        "offsets-nan": (lambda spec, index: spec["offsets"][1].__setitem__(0, float("nan")), "NaN"),
        "names-repeated": (
            lambda spec, index: spec["joint_names"].__setitem__(2, spec["joint_names"][1]),
            "more than once",
        ),
        "major-unknown": (lambda spec, index: spec.update(major_joints=["nope"]), "skeleton definition"),
        "no-names": (lambda spec, index: spec.pop("joint_names"), "joint_names"),
    }
    for kind, (change, expected) in specs.items():
        add(
            Case(
                f"baseline-bvh-store-spec-{kind}",
                lambda w, d: _s("baseline", "zero-velocity", "--protocol", "bvh-spl", "--data", d / "store"),
                expected,
                setup=damaged_spec(change),
            )
        )
        add(
            Case(
                f"train-bvh-store-spec-{kind}",
                lambda w, d: _s(
                    "train",
                    "synthetic/rnn-spl",
                    *FAST,
                    "data.dataset=bvh",
                    "eval.protocol=bvh-spl",
                    "--data",
                    d / "store",
                    "--out",
                    d / "run",
                    "--no-progress",
                ),
                expected,
                setup=damaged_spec(change),
            )
        )

    # ---- A5. nonsense numbers
    numbers = [
        (
            "prepare-bvh-fps-zero",
            lambda w, d: _s("prepare", "bvh", "--raw", w.root, "--out", d / "s", "--fps", "0"),
            "--fps",
        ),
        (
            "prepare-bvh-fps-nan",
            lambda w, d: _s("prepare", "bvh", "--raw", w.root, "--out", d / "s", "--fps", "nan"),
            "--fps",
        ),
        (
            "prepare-bvh-fps-negative",
            lambda w, d: _s("prepare", "bvh", "--raw", w.root, "--out", d / "s", "--fps=-60"),
            "--fps",
        ),
        (
            "prepare-amass-source-fps-zero",
            lambda w, d: _s("prepare", "amass", "--raw", w.amass, "--out", d / "s", "--source-fps", "0"),
            "--source-fps",
        ),
        (
            "export-scale-nan",
            lambda w, d: _s("export", "bvh", w.bvh, "--out", d / "o.bvh", "--scale", "nan"),
            "--scale",
        ),
        ("export-scale-zero", lambda w, d: _s("export", "bvh", w.bvh, "--out", d / "o.bvh", "--scale", "0"), "--scale"),
        (
            "export-scale-inf",
            lambda w, d: _s("export", "bvh", w.bvh, "--out", d / "o.bvh", "--scale", "inf"),
            "--scale",
        ),
        (
            "export-fps-zero",
            lambda w, d: _s("export", "bvh", w.preds, "--skeleton", "smpl", "--out", d / "o.bvh", "--fps", "0"),
            "--fps",
        ),
        (
            "export-start-negative",
            lambda w, d: _s("export", "bvh", w.bvh, "--out", d / "o.bvh", "--start=-1"),
            "--start",
        ),
        (
            "export-frames-zero",
            lambda w, d: _s("export", "bvh", w.bvh, "--out", d / "o.bvh", "--frames", "0"),
            "--frames",
        ),
        (
            "export-sample-out-of-range",
            lambda w, d: _s("export", "bvh", w.preds, "--skeleton", "smpl", "--out", d / "o.bvh", "--sample", "9"),
            "--sample",
        ),
        ("render-every-zero", lambda w, d: _s("render", w.bvh, "--out", d / "o.png", "--every", "0"), "--every"),
        (
            "render-fps-nan",
            lambda w, d: _s("render", w.preds, "--skeleton", "smpl", "--out", d / "o.gif", "--fps", "nan"),
            "--fps",
        ),
        (
            "render-sample-negative",
            lambda w, d: _s("render", w.preds, "--skeleton", "smpl", "--out", d / "o.gif", "--sample=-1"),
            "--sample",
        ),
        (
            "render-seed-frames-negative",
            lambda w, d: _s("render", w.bvh, "--out", d / "o.gif", "--seed-frames=-2"),
            "--seed-frames",
        ),
        ("render-start-beyond", lambda w, d: _s("render", w.bvh, "--out", d / "o.gif", "--start", "100000"), "--start"),
        (
            "evaluate-target-frames-zero",
            lambda w, d: _s("evaluate", w.ckpt, "--protocol", "amass-spl", "--data", w.store, "--target-frames", "0"),
            "--target-frames",
        ),
        (
            "baseline-target-frames-huge",
            lambda w, d: _s(
                "baseline", "zero-velocity", "--protocol", "amass-spl", "--data", w.store, "--target-frames", "9999"
            ),
            "target-frames",
        ),
        ("demo-steps-zero", lambda w, d: _s("demo", "--out", d / "demo", "--steps", "0"), "--steps"),
        ("demo-steps-text", lambda w, d: _s("demo", "--out", d / "demo", "--steps", "many"), "--steps"),
        ("demo-seed-negative", lambda w, d: _s("demo", "--out", d / "demo", "--seed=-1"), "--seed"),
    ]
    for id_, argv, expected in numbers:
        add(Case(id_, argv, expected))
    overrides = {
        "train.decay_rate=-0.5": "train.decay_rate",
        "train.decay_rate=1.5": "train.decay_rate",
        "train.clip=-1": "train.clip",
        "train.max_steps=0": "train.max_steps",
        "train.lr=nan": "train.lr",
        "train.lr=0": "train.lr",
        "train.lr=inf": "train.lr",
        "train.min_improvement=-1": "train.min_improvement",
        "train.patience=-1": "train.patience",
        "model.hidden=0": "hidden",
        "model.input_dropout=1.5": "input_dropout",
        "model.teacher_forcing_decay=0": "teacher_forcing_decay",
        "model.norm_penalty=nan": "norm_penalty",
        "data.batch_size=0": "data.batch_size",
        "train.device=tpu": "train.device",
        "eval.validation_frames=-3": "eval.validation_frames",
        "train.lr=fast": "train.lr",
        "model=5": "'model'",
        "train.lrr=1": "train.lrr",
        "train.seed=-1": "train.seed",
        "model.spl_tree_seed=-4": "spl_tree_seed",
        "train.max_steps=-1": "train.max_steps",
        "eval.validation_frames=5000": "eval.validation_frames",
        "data.windows=sometimes": "data.windows",
        "train.loss=l7": "train.loss",
        "model.backbone=transformer": "transformer",
        "model.head=mlp": "head",
        "data.representation=euler": "representation",
        "data.seed_frames=5000": "store",
        "eval.protocol=h36m-srnn": "protocol",
    }
    for item, expected in overrides.items():
        add(
            Case(
                f"train-override-{item}",
                lambda w, d, o=item: _s(
                    "train", "synthetic/rnn-spl", *FAST, o, "--data", w.store, "--out", d / "run", "--no-progress"
                ),
                expected,
            )
        )
    if not torch.cuda.is_available():
        add(
            Case(
                "train-device-cuda-on-cpu-build",
                lambda w, d: _s(
                    "train",
                    "synthetic/rnn-spl",
                    *FAST,
                    "train.device=cuda",
                    "--data",
                    w.store,
                    "--out",
                    d / "run",
                    "--no-progress",
                ),
                "train.device=cuda",
            )
        )
    add(
        Case(
            "train-resume-with-bad-override",
            lambda w, d: _s("train", "--resume", d / "run", "train.clip=-2", "--no-progress"),
            "train.clip",
            setup=lambda w, d: shutil.copytree(w.run, d / "run"),
        )
    )

    # ---- A6. YAML configs, split lists, reports, usage
    yamls = {
        "model-number": ("model: 5\n", "'model'"),
        "train-list": ("train: [1, 2]\n", "'train'"),
        "not-a-mapping": ("- a\n", "mapping"),
        "bad-yaml": ("train: {lr: [\n", "not a YAML config"),
        "base-number": ("base: 7\n", "'base'"),
        "binary": (b"\xff\xfe\x00garbage", "cfg.yaml"),
        "unknown-base": ("base: nope/nothing\n", "unknown preset"),
    }
    for kind, (text, expected) in yamls.items():
        add(
            Case(
                f"train-yaml-{kind}",
                lambda w, d: _s("train", d / "cfg.yaml", "--data", w.store, "--out", d / "run", "--no-progress"),
                expected,
                setup=lambda w, d, t=text: _write(d / "cfg.yaml", t),
            )
        )
    add(
        Case(
            "train-yaml-missing",
            lambda w, d: _s("train", d / "none.yaml", "--data", w.store, "--out", d / "run"),
            "none.yaml",
        )
    )
    add(
        Case(
            "train-unknown-preset",
            lambda w, d: _s("train", "amass/nothing", "--data", w.store, "--out", d / "run"),
            "unknown preset",
        )
    )

    split_cases = {
        "binary": (
            lambda d: _write(d / "splits" / "training_fnames.txt", os.urandom(100) + b"\xff"),
            "training_fnames.txt",
        ),
        "empty": (lambda d: _write(d / "splits" / "training_fnames.txt", "\n# nothing\n"), "name no files"),
        "none": (lambda d: _folder(d / "splits"), "no split lists"),
        "unmatched": (
            lambda d: _write(d / "splits" / "training_fnames.txt", "CMU/other/x_poses.npz\n"),
            "matches no entry",
        ),
    }
    for kind, (make, expected) in split_cases.items():
        for dataset, raw in (("amass", "amass"), ("bvh", "root")):
            add(
                Case(
                    f"prepare-{dataset}-splits-{kind}",
                    lambda w, d, r=raw, ds=dataset: _s(
                        "prepare", ds, "--raw", getattr(w, r), "--out", d / "store", "--splits", d / "splits"
                    ),
                    expected,
                    setup=lambda w, d, m=make: m(d),
                )
            )
    add(
        Case(
            "prepare-amass-splits-missing",
            lambda w, d: _s("prepare", "amass", "--raw", w.amass, "--out", d / "s", "--splits", d / "nope"),
            "nope",
        )
    )
    add(
        Case(
            "prepare-raw-missing",
            lambda w, d: _s("prepare", "h36m", "--raw", d / "nothing", "--out", d / "s"),
            "nothing",
        )
    )
    add(
        Case(
            "prepare-raw-empty",
            lambda w, d: _s("prepare", "cmu", "--raw", _folder(d / "raw"), "--out", d / "s"),
            "no motion files",
        )
    )
    add(
        Case(
            "prepare-unknown-dataset",
            lambda w, d: _s("prepare", "mocapx", "--raw", w.amass, "--out", d / "s"),
            "mocapx",
        )
    )
    add(
        Case(
            "prepare-over-a-foreign-folder",
            lambda w, d: _s("prepare", "amass", "--raw", w.amass, "--out", d / "mine"),
            "not a posecast store",
            setup=lambda w, d: _existing(d / "mine", "notes.txt"),
        )
    )

    reports = {
        "binary": (os.urandom(64) + b"\xff", "r.json"),
        "list": ("[1, 2]", "not a posecast result"),
        "number": ("3", "not a posecast result"),
        "not-json": ("{nope", "invalid JSON"),
        "wrong-types": ('{"protocol": 1, "per_frame": {}, "until": {}}', "'protocol'"),
        "missing-keys": ('{"protocol": "amass-spl"}', "not a posecast result"),
    }

    def damaged_result(change):
        def setup(w, d):
            result = json.loads(w.result.read_text())
            change(result)
            _write(d / "r.json", json.dumps(result))

        return setup

    damaged = {
        "until-string": (lambda r: r["until"][next(iter(r["until"]))].update(joint_angle="x"), "until."),
        "pck-string": (lambda r: r["per_frame"].update(pck="x"), "per_frame.pck"),
        "series-strings": (lambda r: r["per_frame"].update(joint_angle=["a", "b"]), "per_frame.joint_angle"),
        "n-samples-string": (lambda r: r.update(n_samples="many"), "n_samples"),
        "until-keys": (lambda r: r.update(until={"x": {}}), "no value until"),
    }
    for kind, (change, expected) in damaged.items():
        add(
            Case(
                f"report-result-{kind}",
                lambda w, d: _s("report", d / "r.json", w.result, "--out", d / "rep"),
                expected,
                setup=damaged_result(change),
            )
        )
    for kind, (text, expected) in reports.items():
        add(
            Case(
                f"report-{kind}",
                lambda w, d: _s("report", d / "r.json", "--out", d / "rep"),
                expected,
                setup=lambda w, d, t=text: _write(d / "r.json", t),
            )
        )
    add(Case("report-run-without-results", lambda w, d: _s("report", _folder(d / "run")), "no evaluation result"))
    add(Case("report-missing", lambda w, d: _s("report", d / "nothing.json"), "nothing.json"))

    usage = {
        "unknown-command": (["frobnicate"], "frobnicate"),
        "score-no-pred": (["score", "--protocol", "amass-spl"], "--pred"),
        "list-what": (["list", "everything"], "everything"),
        "export-format": (["export", "fbx", "x", "--out", "y"], "fbx"),
        "render-skeleton": (["render", "x.npz", "--out", "y.png", "--skeleton", "robot"], "robot"),
        "score-protocol": (["score", "--protocol", "nope", "--pred", "PREDS"], "nope"),
        "score-rep": (["score", "--protocol", "amass-spl", "--pred", "PREDS", "--rep", "euler"], "euler"),
        "score-skeleton": (["score", "--protocol", "amass-spl", "--pred", "PREDS", "--skeleton", "robot"], "robot"),
        "score-missing-file": (["score", "--protocol", "amass-spl", "--pred", "MISSING"], "missing.npz"),
        "render-suffix": (["render", "PREDS", "--skeleton", "smpl", "--out", "OUT.jpg"], ".jpg"),
        "export-suffix": (["export", "bvh", "PREDS", "--skeleton", "smpl", "--out", "OUT.fbx"], ".bvh"),
        "evaluate-protocol": (["evaluate", "CKPT", "--protocol", "nope", "--data", "STORE"], "nope"),
        "evaluate-data-missing": (["evaluate", "CKPT", "--protocol", "amass-spl", "--data", "MISSING"], "missing"),
        "baseline-name": (["baseline", "oracle", "--protocol", "amass-spl", "--data", "STORE"], "oracle"),
        "train-nothing": (["train"], "PRESET_OR_YAML"),
        "train-resume-nothing": (["train", "--resume", "MISSING"], "nothing to resume"),
        "train-run-exists": (["train", "synthetic/rnn-spl", "--data", "STORE", "--out", "RUN"], "holds a run already"),
        "render-nothing": (["render", "--out", "OUT.png"], "INPUT"),
        "train-out-empty": (["train", "synthetic/rnn-spl", "--data", "STORE", "--out="], "--out is empty"),
        "train-resume-empty": (["train", "--resume="], "--resume is empty"),
        "prepare-raw-empty-string": (["prepare", "amass", "--raw=", "--out", "OUT.png"], "--raw is empty"),
        "score-json-empty": (["score", "--protocol", "amass-spl", "--pred", "PREDS", "--json="], "--json is empty"),
        "report-empty": (["report", ""], "is empty"),
        "baseline-data-a-file": (
            ["baseline", "zero-velocity", "--protocol", "amass-spl", "--data", "PREDS"],
            "preds.npz",
        ),
        "evaluate-data-a-file": (["evaluate", "CKPT", "--protocol", "amass-spl", "--data", "PREDS"], "preds.npz"),
        "train-data-a-file": (["train", "synthetic/rnn-spl", "--data", "PREDS", "--out", "NEWRUN"], "preds.npz"),
        "prepare-raw-a-file": (["prepare", "amass", "--raw", "PREDS", "--out", "NEWRUN"], "preds.npz"),
        "evaluate-checkpoint-is-a-store": (
            ["evaluate", "STORE", "--protocol", "amass-spl", "--data", "STORE"],
            "no checkpoints",
        ),
    }

    def expand(args, w, d):
        table = {
            "PREDS": w.preds,
            "CKPT": w.ckpt,
            "STORE": w.store,
            "RUN": w.run,
            "MISSING": d / "missing.npz",
            "OUT.jpg": d / "o.jpg",
            "OUT.fbx": d / "o.fbx",
            "OUT.png": d / "o.png",
            "NEWRUN": d / "newrun",
        }
        return [str(table.get(a, a)) for a in args]

    for kind, (args, expected) in usage.items():
        add(Case(f"usage-{kind}", lambda w, d, a=args: expand(a, w, d), expected))
    return cases


CASES = _cases()


# --------------------------------------------------------------------------- the runner


def _snapshot(*roots: Path) -> dict[str, tuple]:
    """Every file and folder below ``roots``: content hash and mode (folders: mode only)."""
    state = {}
    for root in roots:
        for dirpath, dirnames, filenames in os.walk(root):
            for name in dirnames:
                p = Path(dirpath) / name
                state[str(p)] = ("dir", p.stat().st_mode)
            for name in filenames:
                p = Path(dirpath) / name
                if name == "pwned":
                    state[str(p)] = ("PWNED",)
                    continue
                state[str(p)] = (hashlib.sha1(p.read_bytes()).hexdigest(), p.stat().st_mode)
    return state


def _fail_writes(monkeypatch) -> None:
    """Every flush to disk fails as on a full disk (what atomic writes and the store writer call last)."""

    def full(fd):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(os, "fsync", full)


@pytest.mark.parametrize("case", CASES, ids=[c.id for c in CASES])
def test_bad_input(case: Case, w, tmp_path, capsys, monkeypatch):
    if "read-only" in case.id and os.access("/sys", os.W_OK) and _sys_writable():
        pytest.skip("/sys is writable on this machine: no read-only folder to test with")
    d = tmp_path / "case"
    d.mkdir()
    if case.setup is not None:
        case.setup(w, d)
    argv = case.argv(w, d)
    before = _snapshot(d, w.root)
    capsys.readouterr()
    if case.disk_full:
        _fail_writes(monkeypatch)
    code = main(argv)
    monkeypatch.undo()
    captured = capsys.readouterr()
    lines = captured.err.splitlines()
    assert "Traceback" not in captured.err, captured.err
    assert code == 2, f"exit {code}, stderr: {captured.err!r}"
    assert len(lines) == 1, f"expected one stderr line, got {len(lines)}: {captured.err!r}"
    assert lines[0].startswith("posecast"), lines[0]
    assert case.expected.lower() in lines[0].lower(), f"{case.expected!r} not in {lines[0]!r}"
    after = _snapshot(d, w.root)
    changed = sorted(k for k in before.keys() | after.keys() if before.get(k) != after.get(k))
    assert not changed, f"files changed, appeared or vanished: {changed}"


_SYS_WRITABLE = None


def _sys_writable() -> bool:
    global _SYS_WRITABLE
    if _SYS_WRITABLE is None:
        import tempfile

        try:
            fd, name = tempfile.mkstemp(dir="/sys")
            os.close(fd)
            os.unlink(name)
            _SYS_WRITABLE = True
        except OSError:
            _SYS_WRITABLE = False
    return _SYS_WRITABLE


def test_the_table_covers_every_command():
    from posecast.cli import COMMAND_MODULES

    commands = {c.id.split("-")[0] for c in CASES}
    wanted = {m.removesuffix("_cmd") for m in COMMAND_MODULES} - {"view", "import"}  # those two have their own suites
    assert wanted - {"list"} <= commands, wanted - commands
    assert len(CASES) >= 300


# --------------------------------------------------------------------------- a few as real processes


SUBPROCESS = [
    "evaluate-checkpoint-truncated",
    "render-bvh-deep",
    "score-out-read-only",
    "train-store-nan-poses",
    "report-binary",
]


@pytest.mark.parametrize("case", [c for c in CASES if c.id in SUBPROCESS], ids=lambda c: c.id)
def test_bad_input_in_a_real_process(case: Case, w, tmp_path):
    """The ``posecast`` entry point itself: exit status 2 and one line, as a shell sees them."""
    import subprocess
    import sys

    if "read-only" in case.id and _sys_writable():
        pytest.skip("/sys is writable on this machine")
    d = tmp_path / "case"
    d.mkdir()
    if case.setup is not None:
        case.setup(w, d)
    argv = case.argv(w, d)
    before = _snapshot(d, w.root)
    proc = subprocess.run(
        [sys.executable, "-m", "posecast", *argv], check=False, capture_output=True, text=True, timeout=300
    )
    assert proc.returncode == 2, proc.stderr
    assert len(proc.stderr.splitlines()) == 1 and "Traceback" not in proc.stderr, proc.stderr
    assert case.expected.lower() in proc.stderr.lower()
    assert _snapshot(d, w.root) == before
