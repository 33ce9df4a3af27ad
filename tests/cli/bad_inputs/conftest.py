"""The good inputs every bad-input case shares, and the check each case passes: exit code 2, one stderr
line naming the file or argument and the problem, no traceback, nothing already on disk changed (no file
written, replaced, removed or left behind). Commands run in-process through ``posecast.cli.main`` (the
``posecast`` script's code path, minus the interpreter start).
"""

from __future__ import annotations

import errno
import hashlib
import os
import tempfile
from functools import cache
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from posecast.cli import main
from posecast.data.formats.bvh import write_bvh
from posecast.data.synthetic import generate, write_synthetic_store

from .kit import TINY, Case, rotmats


@pytest.fixture(scope="session")
def w(tmp_path_factory):
    """A store, a trained run, a predictions file, a BVH file, an AMASS folder, a BVH store, a result JSON."""
    root = tmp_path_factory.mktemp("good")
    store = root / "store"
    write_synthetic_store(store, num_sequences=12, seed=0, length=200)
    run = root / "run"
    train = ["train", "synthetic/rnn-spl", *TINY, "--data", str(store), "--out", str(run), "--no-progress", "--no-eval"]
    assert main(train) == 0
    preds = root / "preds.npz"
    np.savez(preds, pred=rotmats(2, 6), target=rotmats(2, 6, seed=1), seed=rotmats(2, 4, seed=2))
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
    baseline = ["baseline", "zero-velocity", "--protocol", "amass-spl", "--data", str(store), "--json", str(result)]
    assert main(baseline) == 0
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


def snapshot(*roots: Path) -> dict[str, tuple]:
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


@cache
def sys_writable() -> bool:
    """Whether this machine lets us write into /sys (then the read-only cases have nothing to test)."""
    try:
        fd, name = tempfile.mkstemp(dir="/sys")
    except OSError:
        return False
    os.close(fd)
    os.unlink(name)
    return True


def assert_one_error_line(case: Case, code: int, err: str) -> None:
    lines = err.splitlines()
    assert "Traceback" not in err, err
    assert code == 2, f"exit {code}, stderr: {err!r}"
    assert len(lines) == 1, f"expected one stderr line, got {len(lines)}: {err!r}"
    line = lines[0].lower()
    assert line.startswith("posecast"), lines[0]
    assert case.where.lower() in line, f"{case.where!r} (what is at fault) not in {lines[0]!r}"
    assert case.reason.lower() in line, f"{case.reason!r} (the problem) not in {lines[0]!r}"


def prepared(case: Case, w, tmp_path: Path) -> tuple[Path, list, dict]:
    """The case's folder with its setup done, its argv, and a snapshot of everything that must not change."""
    if "read-only" in case.id and sys_writable():
        pytest.skip("/sys is writable on this machine: no read-only folder to test with")
    d = tmp_path / "case"
    d.mkdir()
    if case.setup is not None:
        case.setup(w, d)
    return d, case.argv(w, d), snapshot(d, w.root)


@pytest.fixture
def check_bad_input(w, tmp_path, capsys, monkeypatch):
    """``check_bad_input(case)``: run the case's command in-process and check the refusal."""

    def check(case: Case) -> None:
        d, argv, before = prepared(case, w, tmp_path)
        capsys.readouterr()
        for name, value in case.env:
            monkeypatch.setenv(name, value)
        if case.disk_full:
            # from the n-th flush to disk on, every one fails as on a full disk (what atomic writes and the
            # store writer call last): True the first, 3 after two files were written whole
            flushes, real = [0], os.fsync

            def full(fd):
                flushes[0] += 1
                if flushes[0] < int(case.disk_full):
                    return real(fd)
                raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

            monkeypatch.setattr(os, "fsync", full)
        code = main(argv)
        monkeypatch.undo()
        assert_one_error_line(case, code, capsys.readouterr().err)
        after = snapshot(d, w.root)
        changed = sorted(k for k in before.keys() | after.keys() if before.get(k) != after.get(k))
        assert not changed, f"files changed, appeared or vanished: {changed}"

    return check
