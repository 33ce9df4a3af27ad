"""The bad-input cases' parts: the case type, the makers of bad files, case groups several commands share.

A case is (id, argv, where, reason, setup): ``setup(w, d)`` makes the bad input in the case's own folder
``d`` (``w`` holds the good inputs every case shares, built once in ``conftest.py``); ``argv(w, d)`` is the
command line. The one stderr line must name ``where`` (the file, key or argument at fault) and ``reason``
(a phrase of the problem: ``"NaN"``, ``"not a posecast checkpoint"``, ``"unknown key"``).
"""

from __future__ import annotations

import functools
import os
import shutil
import tempfile
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch

TINY = [
    "model.rnn.hidden=16",
    "model.rnn.embed=8",
    "model.spl.hidden=4",
    "train.max_steps=4",
    "train.validate_every=2",
    "train.checkpoint_every=2",
    "train.device=cpu",
]
FAST = [*TINY[:-4], "train.max_steps=2", "train.validate_every=2", "train.checkpoint_every=2", "train.device=cpu"]


@dataclass(frozen=True)
class Case:
    id: str
    argv: Callable  # (w, d) -> list[str]
    where: str  # the file, key or argument the error line names
    reason: str  # a phrase of the problem the error line states
    setup: Callable | None = None  # (w, d) -> anything; makes the bad input in d
    disk_full: bool | int = False  # the n-th flush to disk (True: the first) and every later one fail with ENOSPC
    env: tuple[tuple[str, str], ...] = ()  # environment variables set while the command runs


def s(*parts) -> list[str]:
    """A command line of paths and words."""
    return [str(p) for p in parts]


# --------------------------------------------------------------------------- good inputs and files


def rotmats(n: int, t: int, joints: int = 15, *, seed: int = 0) -> np.ndarray:
    """``(n, t, joints·9)`` random rotation matrices, flat as a predictions file holds them."""
    from posecast.rotations import expmap_to_rotmat

    rng = np.random.default_rng(seed)
    rot = expmap_to_rotmat(torch.as_tensor(rng.normal(scale=0.3, size=(n, t, joints, 3))))
    return rot.reshape(n, t, joints * 9).numpy()


def write(path: Path, data: bytes | str) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_bytes(data.encode() if isinstance(data, str) else data)
    return path


def blocker(d: Path) -> Path:
    """A plain file where a folder must be."""
    return write(d / "blocker", "a file, not a folder\n")


def folder(path: Path) -> Path:
    path.mkdir(parents=True, exist_ok=True)
    return path


def existing(d: Path, name: str) -> Path:
    """An output that exists before the command runs (it must come out byte-identical)."""
    return write(d / name, f"old {name}\n")


def truncated(src: Path, path: Path) -> Path:
    data = src.read_bytes()
    return write(path, data[: len(data) // 2])


def copy_of(attr: str, name: str) -> Callable:
    """A setup that copies the good input ``w.<attr>`` (file or folder) to ``d / name``."""

    def setup(w, d):
        src = getattr(w, attr)
        return shutil.copy(src, d / name) if src.is_file() else shutil.copytree(src, d / name)

    return setup


# --------------------------------------------------------------------------- outputs that cannot be written


def file_output_cases(name: str, argv: Callable, suffix: str) -> list[Case]:
    """``argv(w, out)`` writes the file ``out``: under a file, a folder of that name, read-only, disk full."""
    out = f"out{suffix}"
    return [
        Case(
            f"{name}-out-under-a-file",
            lambda w, d: argv(w, d / "blocker" / out),
            "blocker",
            "is a file, not a folder",
            setup=lambda w, d: blocker(d),
        ),
        Case(
            f"{name}-out-is-a-folder",
            lambda w, d: argv(w, d / out),
            out,
            "must be a file, but it is a folder",
            setup=lambda w, d: folder(d / out),
        ),
        Case(f"{name}-out-read-only", lambda w, d: argv(w, Path("/sys") / out), "/sys", "cannot write"),
        Case(
            f"{name}-disk-full",
            lambda w, d: argv(w, d / out),
            out,
            "No space left on device",
            setup=lambda w, d: existing(d, out),
            disk_full=True,
        ),
    ]


def folder_output_cases(name: str, argv: Callable, *, disk_full: bool = True) -> list[Case]:
    """``argv(w, out)`` writes into the folder ``out``: under a file, a file of that name, read-only, disk full."""
    cases = [
        Case(
            f"{name}-out-under-a-file",
            lambda w, d: argv(w, d / "blocker" / "out"),
            "blocker",
            "is a file, not a folder",
            setup=lambda w, d: blocker(d),
        ),
        Case(
            f"{name}-out-is-a-file",
            lambda w, d: argv(w, d / "out"),
            "out",
            "must be a folder",
            setup=lambda w, d: existing(d, "out"),
        ),
        Case(f"{name}-out-read-only", lambda w, d: argv(w, Path("/sys/posecast-out")), "/sys", "cannot write"),
    ]
    if disk_full:
        cases.append(
            Case(f"{name}-disk-full", lambda w, d: argv(w, d / "out"), "out", "No space left on device", disk_full=True)
        )
    return cases


def output_is_input_case(name: str, argv: Callable, setup: Callable, where: str) -> Case:
    return Case(f"{name}-output-is-its-input", argv, where, "names an input of this command", setup=setup)


# --------------------------------------------------------------------------- damaged checkpoints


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


def bad_checkpoint(kind: str) -> Callable:
    def make(w, d):
        path = d / "bad.pt"
        if kind == "empty":
            write(path, b"")
        elif kind == "truncated":
            truncated(w.ckpt, path)
        elif kind == "garbage":
            write(path, os.urandom(4096))
        elif kind == "text":
            write(path, "model: rnn\n")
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
        elif kind == "nan-weights":
            ckpt = torch.load(w.ckpt, weights_only=True)
            key = next(k for k, v in ckpt["model"].items() if v.is_floating_point())
            ckpt["model"][key].view(-1)[0] = float("nan")
            torch.save(ckpt, path)
        elif kind == "folder":
            folder(path)
        return path

    return make


#: kind → the phrase of the problem (random bytes may read as a damaged zip or as no torch file at all,
#: hence "not a posecast checkpoint", which both lines say)
CHECKPOINT_DAMAGE = {
    "empty": "empty file",
    "truncated": "damaged, truncated",
    "garbage": "not a posecast checkpoint",
    "text": "not a posecast checkpoint",
    "tensor": "holds a Tensor, not a dict",
    "no-format": "format None",
    "other-format": "format 'someone-else-2'",
    "wrong-shapes": "damaged checkpoint",
    "code": "nothing in it was run",
    "missing-entries": "damaged checkpoint",
    "nan-weights": "holds NaN or infinite weights",
    "folder": "no checkpoints/best.pt",
}


def checkpoint_cases(command: str, argv: Callable) -> list[Case]:
    """``argv(w, d, checkpoint)`` reads a checkpoint: every kind of damage, and a run folder without one."""
    cases = [
        Case(
            f"{command}-checkpoint-{kind}",
            lambda w, d: argv(w, d, d / "bad.pt"),
            "bad.pt",
            reason,
            setup=bad_checkpoint(kind),
        )
        for kind, reason in CHECKPOINT_DAMAGE.items()
    ]
    cases.append(
        Case(
            f"{command}-run-folder-without-checkpoints",
            lambda w, d: argv(w, d, folder(d / "run")),
            "run",
            "no checkpoints/best.pt",
        )
    )
    return cases


# --------------------------------------------------------------------------- damaged prediction files


def bad_predictions(kind: str) -> Callable:
    def make(w, d):
        path = d / "bad.npz"
        good = {"pred": rotmats(2, 6), "target": rotmats(2, 6, seed=1)}
        if kind == "empty":
            write(path, b"")
        elif kind == "truncated":
            truncated(w.preds, path)
        elif kind == "not-zip":
            write(path, "pred,target\n1,2\n")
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
            folder(path)
        return path

    return make


UNREADABLE_NPZ = ("empty", "truncated", "not-zip", "npy", "object")
PREDICTION_DAMAGE = {
    "string": "expected floating-point numbers",
    "integer": "int64 values",
    "nan": "NaN",
    "shape": "values a frame",
    "folder": "a folder, not a",
}


def prediction_cases(command: str, argv: Callable, *, unreadable: str) -> list[Case]:
    """``argv(w, d, predictions)`` reads a predictions file; ``unreadable``: the command's phrase for a bad npz."""
    reasons = {**dict.fromkeys(UNREADABLE_NPZ, unreadable), **PREDICTION_DAMAGE}
    return [
        Case(
            f"{command}-predictions-{kind}",
            lambda w, d: argv(w, d, d / "bad.npz"),
            "bad.npz",
            reason,
            setup=bad_predictions(kind),
        )
        for kind, reason in reasons.items()
    ]


# --------------------------------------------------------------------------- damaged motion files


def amass_file(d: Path, **fields) -> Path:
    path = d / "raw" / "train" / "A" / "bad_poses.npz"
    path.parent.mkdir(parents=True, exist_ok=True)
    base = {"poses": np.zeros((400, 156)), "mocap_framerate": np.array(120.0), "betas": np.zeros(16)}
    base.update(fields)
    np.savez(path, **{k: v for k, v in base.items() if v is not None})
    return path


#: kind → (fields, what the line names, the problem)
AMASS_DAMAGE = {
    "framerate-string": ({"mocap_framerate": np.array("fast")}, "mocap_framerate", "expected numbers"),
    "framerate-2d": ({"mocap_framerate": np.ones((2, 2))}, "mocap_framerate", "must be one number"),
    "framerate-zero": ({"mocap_framerate": np.array(0.0)}, "bad_poses.npz", "invalid frame rate"),
    # 1e12 Hz made the 400 frames last under a nanosecond: one frame at 60 fps, dropped as short without a word
    "framerate-huge": ({"mocap_framerate": np.array(1e12)}, "mocap_framerate", "capture systems record at 1-10000 Hz"),
    "framerate-tiny": ({"mocap_framerate": np.array(1e-3)}, "mocap_framerate", "invalid frame rate 0.001 Hz"),
    "betas-string": ({"betas": np.array(["tall", "thin"])}, "betas", "expected numbers"),
    "poses-string": ({"poses": np.full((400, 156), "0")}, "poses", "expected numbers"),
    "poses-integer": ({"poses": np.zeros((400, 156), np.int64)}, "poses", "expected floating-point"),
    "poses-object": ({"poses": np.array([np.zeros(3), None], dtype=object)}, "bad_poses.npz", "pickled Python objects"),
    "poses-nan": ({"poses": np.full((400, 156), np.nan)}, "bad_poses.npz", "non-finite values"),
    "poses-1d": ({"poses": np.zeros(156)}, "poses", "must be a (T, C) table"),
    "trans-string": ({"trans": np.full((400, 3), "a")}, "trans", "expected numbers"),
    "trans-shape": ({"trans": np.zeros((3, 400))}, "trans", "must have shape (400, 3)"),
    "gender-number": ({"gender": np.array(3.0)}, "gender", "must be one string"),
}


def amass_cases(command: str, argv: Callable) -> list[Case]:
    """``argv(w, d)`` reads ``d/raw`` (or the file ``d/raw/train/A/bad_poses.npz``): every AMASS damage."""
    return [
        Case(f"{command}-amass-{kind}", argv, where, reason, setup=lambda w, d, f=fields: amass_file(d, **f))
        for kind, (fields, where, reason) in AMASS_DAMAGE.items()
    ]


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
    return write(path, "\n".join(lines) + "\n")


def _duplicate_bvh(w, path: Path) -> Path:
    text = w.bvh.read_text()
    names = [line.split()[1] for line in text.splitlines() if line.strip().startswith("JOINT ")]
    return write(path, text.replace(f"JOINT {names[1]}\n", f"JOINT {names[0]}\n", 1))


def bad_bvh(kind: str) -> Callable:
    def make(w, d):
        path = d / "raw" / "bad.bvh"
        if kind == "deep":
            _deep_bvh(path)
        elif kind == "duplicate":
            _duplicate_bvh(w, path)
        elif kind == "binary":
            write(path, b"\x89PNG\r\n\x1a\n\xff\xfe" + os.urandom(200))
        elif kind == "empty":
            write(path, b"")
        elif kind == "truncated":
            truncated(w.bvh, path)
        elif kind == "frame-time-tiny":  # 1e12 frames a second
            text = w.bvh.read_text()
            line = next(x for x in text.splitlines() if x.startswith("Frame Time:"))
            write(path, text.replace(line, "Frame Time: 0.000000000001"))
        return path

    return make


BVH_DAMAGE = {
    "deep": "levels deep",
    "duplicate": "occurs twice",
    "binary": "can't decode",
    "empty": "unexpected end of file",
    "truncated": "frame lines follow",
    "frame-time-tiny": "capture systems record at 1-10000 Hz",
}


def bvh_cases(command: str, argv: Callable) -> list[Case]:
    """``argv(w, d)`` reads ``d/raw`` (or the file ``d/raw/bad.bvh``): every BVH damage."""
    return [
        Case(f"{command}-bvh-{kind}", argv, "bad.bvh", reason, setup=bad_bvh(kind))
        for kind, reason in BVH_DAMAGE.items()
    ]


def binary_text(path: str) -> Callable:
    return lambda w, d: write(d / "raw" / path, os.urandom(300) + b"\xff")


# --------------------------------------------------------------------------- damaged stores


def damaged_store(kind: str) -> Callable:
    def make(w, d):
        import json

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
        elif kind == "empty-sequence":
            index["sequences"][0]["length"] = 0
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
            truncated(w.store / "poses.npy", store / "poses.npy")
        elif kind == "binary-index":
            write(index_file, os.urandom(64) + b"\xff")
            return store
        elif kind == "no-index":
            index_file.unlink()
            return store
        index_file.write_text(json.dumps(index))
        return store

    return make


#: kind → (what the line names, the problem)
STORE_DAMAGE = {
    "index-list": ("index.json", "not a store index"),
    "no-sequences": ("index.json", "no 'sequences' entry"),
    "start-string": ("index.json", "start and length must be integers"),
    "negative-start": ("index.json", "lie outside"),
    "beyond-end": ("index.json", "lie outside"),
    "empty-sequence": ("index.json", "an empty sequence"),
    "unknown-field": ("colour", "unknown fields"),
    "fps-string": ("'fps'", "wrong type"),
    "records-not-objects": ("sequence 0", "not an object"),
    "bad-split": ("holdout", "is none of"),
    "integer-poses": ("poses.npy", "int32 values"),
    "nan-poses": ("poses.npy", "NaN"),
    "truncated-poses": ("poses.npy", "cannot map the store array"),
    "binary-index": ("index.json", "invalid JSON"),
    "no-index": ("store", "prepared store"),  # "not a prepared store" or "needs a prepared store"
}


def store_cases(command: str, argv: Callable) -> list[Case]:
    """``argv(w, d)`` reads the store ``d/store``: every kind of damage."""
    return [
        Case(f"{command}-store-{kind}", argv, where, reason, setup=damaged_store(kind))
        for kind, (where, reason) in STORE_DAMAGE.items()
    ]


def damaged_spec(change: Callable) -> Callable:
    """A copy of the BVH store whose ``index.json`` skeleton definition ``change(spec, index)`` spoils."""

    def setup(w, d):
        import json

        shutil.copytree(w.bvh_store, d / "store")
        index = json.loads((d / "store" / "index.json").read_text())
        change(index["skeleton_spec"], index)
        (d / "store" / "index.json").write_text(json.dumps(index))

    return setup


#: kind → (change, the problem); the line names index.json
SKELETON_DAMAGE = {
    "not-a-mapping": (lambda spec, index: index.update(skeleton_spec="x"), "skeleton definition lacks"),
    "parent-cycle": (
        lambda spec, index: spec.update(parents=[1, 0, *spec["parents"][2:]]),
        "every parent must come before its child",
    ),
    "parent-out-of-range": (
        lambda spec, index: spec["parents"].__setitem__(3, 999),
        "every parent must come before its child",
    ),
    "offsets-short": (lambda spec, index: spec.update(offsets=spec["offsets"][:3]), "3 offsets"),
    "offsets-strings": (lambda spec, index: spec.update(offsets="abc"), "bad skeleton definition"),
    "offsets-nan": (lambda spec, index: spec["offsets"][1].__setitem__(0, float("nan")), "NaN"),
    "names-repeated": (
        lambda spec, index: spec["joint_names"].__setitem__(2, spec["joint_names"][1]),
        "more than once",
    ),
    "major-unknown": (lambda spec, index: spec.update(major_joints=["nope"]), "bad skeleton definition"),
    "no-names": (lambda spec, index: spec.pop("joint_names"), "lacks joint_names"),
}


def spec_cases(command: str, argv: Callable) -> list[Case]:
    """``argv(w, d)`` reads the BVH store ``d/store``: every damage of its skeleton definition."""
    return [
        Case(f"{command}-bvh-store-spec-{kind}", argv, "index.json", reason, setup=damaged_spec(change))
        for kind, (change, reason) in SKELETON_DAMAGE.items()
    ]


def numbers(rows: list[tuple]) -> list[Case]:
    """``(id, argv, where, reason)`` rows of cases with no setup."""
    return [Case(id_, argv, where, reason) for id_, argv, where, reason in rows]


def usage(command: str | None, table: dict[str, tuple[list[str], str, str]]) -> list[Case]:
    """``{kind: (args, where, reason)}``: command lines whose upper-case words stand for the good inputs."""
    prefix = "usage-" if command is None else f"usage-{command}-"
    return [
        Case(f"{prefix}{kind}", lambda w, d, a=args: expand(a, w, d), where, reason)
        for kind, (args, where, reason) in table.items()
    ]


def expand(args: list[str], w, d: Path) -> list[str]:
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


# --------------------------------------------------------------------------- the other AMASS store

#: (store prepared, protocol given, the command the line must name): a protocol of one AMASS store on the other's
OTHER_AMASS_STORES = (("amass", "amass-3d", "amass-3d"), ("amass-3d", "amass-spl", "amass"))


def other_amass_store_cases(command: str, argv: Callable) -> list[Case]:
    """``argv(w, d, protocol)`` scores ``d/{dataset}_store`` with ``protocol``: a store of ``prepare amass`` for
    ``amass-3d`` and the reverse; the line names the store, what it is, and the command that prepares the right one."""

    def setup(dataset):
        from posecast.data.prepare import prepare

        def make(w, d):  # w.amass: sub-datasets "train" and "test"
            prepare(
                dataset, raw=w.amass, out=d / f"{dataset}_store", train_sets="train", test_sets="test", progress=False
            )

        return make

    return [
        Case(
            f"{command}-{protocol}-on-a-{dataset}-store",
            lambda w, d, p=protocol, ds=dataset: argv(w, d / f"{ds}_store", p),
            f"{dataset}_store: a store of `posecast prepare {dataset}`",
            f"does not match protocol {protocol} (smpl_p3d0); `posecast prepare {right}` prepares its data"
            if protocol != "amass-spl"
            else f"does not match protocol {protocol} (smpl); `posecast prepare {right}` prepares its data",
            setup=setup(dataset),
        )
        for dataset, protocol, right in OTHER_AMASS_STORES
    ]


# --------------------------------------------------------------------------- VideoPose3D's positions files


def positions_npz(path: Path, data) -> Path:
    """A file in VideoPose3D's layout (``data_3d_*.npz``): ``positions_3d``, ``data`` pickled in a 0-d object array."""
    path.parent.mkdir(parents=True, exist_ok=True)
    np.savez(path, positions_3d=np.array(data, dtype=object))
    return path


def humaneva_chunks(frames: int = 90, joints: int = 15, value: float = 0.1) -> dict:
    """HumanEva-I's layout with one train and one test chunk of ``frames`` (T, joints, 3) float32 frames."""
    poses = np.full((frames, joints, 3), value, dtype=np.float32)
    return {"Train/S1": {"Walking 1 chunk0": poses}, "Validate/S1": {"Walking 1 chunk0": poses.copy()}}


# --------------------------------------------------------------------------- the stochastic protocols' inputs


@functools.cache
def positions_store() -> Path:
    """A small ``humaneva`` store (12 test windows of humaneva-dlow), made once in a folder of its own: no case
    writes there (a case's bad file is its own folder's)."""
    from posecast.data.prepare import prepare

    root = Path(tempfile.mkdtemp(prefix="posecast-bad-inputs-"))
    rng = np.random.default_rng(3)
    t = np.arange(200)[:, None, None] / 60.0

    def motion(frames):
        return rng.normal(scale=0.3, size=(1, 15, 3)) + 0.1 * np.sin(2 * np.pi * 0.4 * t[:frames]) + t[:frames]

    data = {
        "Train/S1": {"Walking 1 chunk0": motion(150).astype(np.float32)},
        "Validate/S1": {
            "Walking 1 chunk0": motion(180).astype(np.float32),
            "Box 1 chunk0": motion(120).astype(np.float32),
        },
        "Validate/S2": {"Jog 1 chunk0": motion(100).astype(np.float32)},
    }
    prepare("humaneva", raw=positions_npz(root / "data_3d_humaneva15.npz", data), out=root / "store", progress=False)
    return root / "store"


@functools.cache
def positions_windows() -> dict[str, np.ndarray]:
    """``posecast windows --protocol humaneva-dlow`` of :func:`positions_store`, as the arrays of its file."""
    import warnings

    from posecast.evaluation.window_export import protocol_windows

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return protocol_windows(positions_store(), "humaneva-dlow").arrays()


def sampled_predictions(change: Callable | None = None, *, drop: tuple[str, ...] = ()) -> Callable:
    """A setup writing ``d/bad.npz``: K = 2 futures of the small store's windows (the last seen pose held, and held
    a centimetre off) beside the windows file's arrays; ``change(arrays)`` spoils them, ``drop`` leaves keys out."""

    def setup(w, d):
        arrays = dict(positions_windows())
        held = np.repeat(arrays["seed"][:, None, -1:], arrays["target"].shape[1], axis=2)  # (N, 1, T, 14, 3)
        arrays["pred"] = np.concatenate([held, held + np.float32(0.01)], axis=1)  # (N, 2, T, 14, 3) metres
        if change is not None:
            arrays = change(arrays)
        np.savez(d / "bad.npz", **{k: v for k, v in arrays.items() if k not in drop})

    return setup
