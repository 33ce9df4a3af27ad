"""Run folders and stores under faults and concurrency: locks (two processes at once), torn logs,
leftovers of killed processes, file modes, a full disk while training, non-finite validation."""

from __future__ import annotations

import errno
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import torch

from posecast.cli import main
from posecast.data.store import MotionStore, StoreWriter
from posecast.data.synthetic import generate, write_synthetic_store
from posecast.fileio import (
    LockedError,
    atomic_output,
    atomic_write_bytes,
    exclusive_lock,
    load_torch_file,
)

TINY = ["model.rnn.hidden=16", "model.rnn.embed=8", "model.spl.hidden=4", "train.device=cpu", "train.log_every=1"]


def _train_args(run: Path, store: Path, *extra: str) -> list[str]:
    return [
        "train",
        "synthetic/rnn-spl",
        *TINY,
        *extra,
        "--data",
        str(store),
        "--out",
        str(run),
        "--no-progress",
        "--no-eval",
    ]


def _posecast(*args: str, **kwargs) -> subprocess.Popen:
    env = {**os.environ, "PYTHONUNBUFFERED": "1", "OMP_NUM_THREADS": "1"}
    return subprocess.Popen(
        [sys.executable, "-m", "posecast", *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
        **kwargs,
    )


def _wait_until(done, proc: subprocess.Popen, *, timeout: float = 120.0) -> None:
    """Poll ``done()`` while ``proc`` runs; the process ending first, or the timeout, fails the test."""
    deadline = time.monotonic() + timeout
    while not done():
        if proc.poll() is not None:
            raise AssertionError(f"the first process ended before it got there: {proc.communicate()}")
        if time.monotonic() > deadline:
            proc.kill()
            raise AssertionError(f"timed out waiting for {done}")
        time.sleep(0.05)


def _wait_for(path: Path, proc: subprocess.Popen) -> None:
    _wait_until(path.exists, proc)


def _logged_lines(run: Path) -> int:
    """Complete training lines of a log another process is writing (its last line may be half written)."""
    log = run / "log.jsonl"
    return sum(line.endswith("\n") and '"loss"' in line for line in log.open()) if log.is_file() else 0


def _one_error_line(err: str) -> str:
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in err, err
    return lines[0]


def _log_steps(run: Path) -> list[int]:
    return [json.loads(line)["step"] for line in (run / "log.jsonl").read_text().splitlines() if '"loss"' in line]


@pytest.fixture(scope="module")
def store(tmp_path_factory):
    path = tmp_path_factory.mktemp("data") / "store"
    write_synthetic_store(path, num_sequences=12, seed=0, length=200)
    return path


# --------------------------------------------------------------------------- locks, two processes at once


# a `posecast train` process racing this one: 7–17 s on a shared 2-core machine: slow, run by CI's slow step (.ci/run)
@pytest.mark.slow
def test_two_trains_on_one_run_folder(store, tmp_path, capsys):
    run = tmp_path / "run"
    # the first process trains "forever" and never checkpoints; it is killed below
    first = _posecast(
        *_train_args(run, store, "train.max_steps=1000000", "train.validate_every=0", "train.checkpoint_every=0")
    )
    try:
        _wait_for(run / ".lock", first)
        second = _posecast(*_train_args(run, store, "train.max_steps=4"))
        _, err = second.communicate(timeout=120)
        assert first.poll() is None, f"the first process ended: {first.communicate()}"
        assert second.returncode == 2, err
        assert "in use by another posecast process" in _one_error_line(err) and str(first.pid) in err
        _wait_until(lambda: _logged_lines(run) >= 3, first)  # let it log some steps
    finally:
        first.send_signal(signal.SIGKILL)
        first.wait()
    assert (run / ".lock").exists()  # a killed process leaves its lock file; the OS released the lock itself
    assert _log_steps(run)[:3] == [1, 2, 3]
    orphan = run / "checkpoints" / ".last.pt.x1y2z3.tmp"
    orphan.parent.mkdir(exist_ok=True)
    orphan.write_bytes(b"half a checkpoint")
    # a new run after the kill (before any checkpoint): starts a fresh log, cleans the orphan
    assert main(_train_args(run, store, "train.max_steps=4", "train.validate_every=2", "train.checkpoint_every=2")) == 0
    assert _log_steps(run) == [1, 2, 3, 4]
    assert not orphan.exists() and not (run / ".lock").exists()
    assert sorted(p.name for p in (run / "checkpoints").iterdir()) == ["best.pt", "last.pt"]


# two `posecast train --resume` processes: 6–17 s on a shared 2-core machine: slow, run by CI's slow step (.ci/run)
@pytest.mark.slow
def test_two_resumes_at_once_do_not_duplicate_log_lines(store, tmp_path):
    run = tmp_path / "run"
    # patience=0: validating every 2 steps, early stopping would end the first process within a second
    every = ["train.validate_every=2", "train.checkpoint_every=2", "train.patience=0"]
    assert main(_train_args(run, store, "train.max_steps=2", *every)) == 0
    first = _posecast("train", "--resume", str(run), "train.max_steps=1000000", "--no-progress", "--no-eval")
    try:
        _wait_for(run / ".lock", first)
        second = _posecast("train", "--resume", str(run), "train.max_steps=6", "--no-progress", "--no-eval")
        _, err = second.communicate(timeout=120)
        assert first.poll() is None, f"the first process ended: {first.communicate()}"
        assert second.returncode == 2 and "another posecast process" in _one_error_line(err), err
        assert "is training this run now" in err, err
    finally:
        first.send_signal(signal.SIGKILL)
        first.wait()
    steps = _log_steps(run)
    assert len(steps) == len(set(steps)), steps


def test_two_prepares_into_one_store(store, tmp_path):
    out = tmp_path / "store"
    motion = generate(1, seed=0, length=200)[0]
    with StoreWriter(out, dataset="synthetic", skeleton="smpl", fps=60) as writer:  # holds the store's lock
        writer.add(motion, name="a", split="train")
        raw = tmp_path / "raw"
        (raw / "S1").mkdir(parents=True)
        np.savetxt(raw / "S1" / "walking_1.txt", np.zeros((100, 99)), delimiter=",")
        other = _posecast("prepare", "h36m", "--raw", str(raw), "--out", str(out), "--no-progress")
        _, err = other.communicate(timeout=120)
        assert other.returncode == 2 and "in use by another posecast process" in _one_error_line(err)
        with pytest.raises(
            LockedError
        ):  # the lock is per open file: a second writer in this process waits its turn too
            StoreWriter(out, dataset="synthetic", skeleton="smpl", fps=60)
    assert [r.name for r in MotionStore.open(out).records] == ["a"]  # the first writer's store, whole
    assert sorted(p.name for p in tmp_path.iterdir()) == ["raw", "store"]  # no lock file, no temporary folder


def test_a_stale_lock_file_is_no_obstacle(tmp_path):
    lock = tmp_path / ".lock"
    lock.write_text("999999\n")  # a dead process's pid
    with exclusive_lock(lock, what="the thing") as held:
        assert held == lock
        with (
            pytest.raises(LockedError, match="the thing is in use by another posecast process .pid"),
            exclusive_lock(lock, what="the thing"),
        ):
            pass
    assert not lock.exists()


# --------------------------------------------------------------------------- torn logs, resume, leftovers


def test_torn_last_log_line_is_dropped_and_resume_is_bit_identical(store, tmp_path):
    once, twice = tmp_path / "once", tmp_path / "twice"
    common = ["train.validate_every=2", "train.checkpoint_every=4"]
    assert main(_train_args(once, store, "train.max_steps=8", *common)) == 0
    assert main(_train_args(twice, store, "train.max_steps=4", *common)) == 0
    with open(twice / "log.jsonl", "a") as f:
        f.write('{"step": 5, "epoch": 0, "lo')  # the disk filled up in the middle of a line
    assert main(["train", "--resume", str(twice), "train.max_steps=8", "--no-progress", "--no-eval"]) == 0
    a, b = load_torch_file(once / "checkpoints" / "last.pt"), load_torch_file(twice / "checkpoints" / "last.pt")
    for key in a["model"]:
        torch.testing.assert_close(a["model"][key], b["model"][key], rtol=0, atol=0)
    assert _log_steps(twice) == list(range(1, 9))
    lines = (twice / "log.jsonl").read_text().splitlines()
    assert all(json.loads(line) for line in lines)


def test_a_damaged_middle_log_line_is_named(store, tmp_path, capsys):
    run = tmp_path / "run"
    assert main(_train_args(run, store, "train.max_steps=4", "train.validate_every=2", "train.checkpoint_every=2")) == 0
    lines = (run / "log.jsonl").read_text().splitlines()
    lines[1] = "garbage"
    (run / "log.jsonl").write_text("\n".join(lines) + "\n")
    capsys.readouterr()
    assert main(["train", "--resume", str(run), "train.max_steps=6", "--no-progress", "--no-eval"]) == 2
    assert "log.jsonl:2: not a JSON line" in _one_error_line(capsys.readouterr().err)


def test_resuming_a_finished_run_adds_no_restored_best_line(store, tmp_path):
    run = tmp_path / "run"
    assert main(_train_args(run, store, "train.max_steps=4", "train.validate_every=2", "train.checkpoint_every=2")) == 0
    before = (run / "log.jsonl").read_text()
    assert before.count("restored_best") == 1
    assert main(["train", "--resume", str(run), "--no-progress", "--no-eval"]) == 0
    assert (run / "log.jsonl").read_text().count("restored_best") == 1


def test_prepare_cleans_leftovers_of_a_killed_prepare(tmp_path):
    out = tmp_path / "store"
    write_synthetic_store(out, num_sequences=3, seed=0, length=200)
    (tmp_path / ".store.tmp-abc123").mkdir()
    (tmp_path / ".store.tmp-abc123" / "poses.npy").write_bytes(b"half")
    (tmp_path / ".store.old-def456").mkdir()
    write_synthetic_store(out, num_sequences=4, seed=1, length=200)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["store"]
    assert len(MotionStore.open(out)) == 4


def test_a_store_moved_aside_by_a_killed_prepare_comes_back(tmp_path):
    out = tmp_path / "store"
    write_synthetic_store(out, num_sequences=3, seed=0, length=200)
    os.replace(out, tmp_path / ".store.old-xyz")  # killed between the two renames of a replace
    with pytest.raises(RuntimeError, match="fails too"), StoreWriter(out, dataset="synthetic", skeleton="smpl", fps=60):
        raise RuntimeError("this prepare fails too")
    assert len(MotionStore.open(out)) == 3  # the old store is back, not deleted as a leftover
    assert sorted(p.name for p in tmp_path.iterdir()) == ["store"]


# --------------------------------------------------------------------------- modes, a full disk, NaN validation


@pytest.mark.parametrize("mask, new_mode", [(0o022, 0o644), (0o077, 0o600), (0o002, 0o664)])
def test_atomic_writes_keep_the_umask_mode(tmp_path, mask, new_mode):
    old = os.umask(mask)
    try:
        atomic_write_bytes(tmp_path / "a.bin", b"1")
        with atomic_output(tmp_path / "b.png") as tmp:
            tmp.write_bytes(b"2")
    finally:
        os.umask(old)
    assert (tmp_path / "a.bin").stat().st_mode & 0o777 == new_mode
    assert (tmp_path / "b.png").stat().st_mode & 0o777 == new_mode


@pytest.mark.parametrize("mode", [0o644, 0o640, 0o600, 0o664])
def test_overwriting_keeps_the_replaced_files_mode(tmp_path, mode):
    path = tmp_path / "result.json"
    path.write_text("old")
    path.chmod(mode)
    atomic_write_bytes(path, b"new")
    assert path.read_bytes() == b"new" and path.stat().st_mode & 0o777 == mode


def test_run_folder_files_follow_the_umask(store, tmp_path):
    old = os.umask(0o022)
    try:
        run = tmp_path / "run"
        assert (
            main(_train_args(run, store, "train.max_steps=2", "train.validate_every=2", "train.checkpoint_every=2"))
            == 0
        )
    finally:
        os.umask(old)
    for path in (
        run / "config.yaml",
        run / "log.jsonl",
        run / "checkpoints" / "last.pt",
        run / "checkpoints" / "best.pt",
    ):
        assert path.stat().st_mode & 0o777 == 0o644, path


def test_full_disk_while_training_names_the_checkpoint_and_keeps_the_last_good_one(
    store, tmp_path, capsys, monkeypatch
):
    run = tmp_path / "run"
    assert main(_train_args(run, store, "train.max_steps=4", "train.validate_every=2", "train.checkpoint_every=2")) == 0
    good = (run / "checkpoints" / "last.pt").read_bytes()
    real_fsync = os.fsync

    def fsync(fd):
        if ".last.pt." in os.readlink(f"/proc/self/fd/{fd}"):
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        real_fsync(fd)

    monkeypatch.setattr(os, "fsync", fsync)
    capsys.readouterr()
    assert main(["train", "--resume", str(run), "train.max_steps=8", "--no-progress", "--no-eval"]) == 2
    monkeypatch.undo()
    line = _one_error_line(capsys.readouterr().err)
    assert f"{run / 'checkpoints' / 'last.pt'}: cannot write (No space left on device)" in line
    assert (run / "checkpoints" / "last.pt").read_bytes() == good
    assert sorted(p.name for p in (run / "checkpoints").iterdir()) == ["best.pt", "last.pt"]  # no temporary file


def test_full_disk_while_logging_names_the_log(store, tmp_path, capsys, monkeypatch):
    from posecast.training import logging as run_logging

    def full(self, record):
        raise run_logging.InputError(f"{self.path}: cannot write the run log (No space left on device)")

    run = tmp_path / "run"
    monkeypatch.setattr(run_logging.RunLogger, "event", full)
    assert main(_train_args(run, store, "train.max_steps=2", "train.validate_every=2", "train.checkpoint_every=2")) == 2
    assert "log.jsonl: cannot write the run log (No space left on device)" in _one_error_line(capsys.readouterr().err)


def test_non_finite_validation_score_stops_with_a_message(store, tmp_path, capsys, monkeypatch):
    from posecast.training import experiment

    monkeypatch.setattr(experiment, "_validate_fn", lambda cfg, store, forecaster: lambda model: float("nan"))
    run = tmp_path / "run"
    assert main(_train_args(run, store, "train.max_steps=4", "train.validate_every=2", "train.checkpoint_every=2")) == 1
    line = _one_error_line(capsys.readouterr().err)
    assert "validation score nan at step 2" in line and "not finite" in line
    assert not (run / "checkpoints" / "best.pt").exists()
