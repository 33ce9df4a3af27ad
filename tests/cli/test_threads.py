"""torch's thread count is the command line's choice (once per command); the metric library never changes it."""

from __future__ import annotations

import os

import pytest
import roma
import torch

from posecast.cli import main
from posecast.cli._threads import command_threads, idle_cores
from posecast.evaluation import score
from posecast.metrics import per_frame_metrics
from posecast.skeleton import get_skeleton


@pytest.fixture
def thread_calls(monkeypatch):
    """Every ``torch.set_num_threads`` call made while the test runs."""
    calls = []
    real = torch.set_num_threads
    monkeypatch.setattr(torch, "set_num_threads", lambda n: calls.append(n) or real(n))
    return calls


def _rotations(n=4, t=6, joints=15):
    gen = torch.Generator().manual_seed(0)
    target = roma.rotvec_to_rotmat(torch.randn(n, t, joints, 3, generator=gen))
    noise = roma.rotvec_to_rotmat(0.1 * torch.randn(n, t, joints, 3, generator=gen))
    return target @ noise, target


def test_per_frame_metrics_leaves_the_thread_count_alone(thread_calls):
    before = torch.get_num_threads()
    pred, target = _rotations()
    per_frame_metrics(pred.double(), target.double(), skeleton=get_skeleton("smpl"))
    assert thread_calls == [] and torch.get_num_threads() == before


def test_score_leaves_the_thread_count_alone(thread_calls):
    before = torch.get_num_threads()
    pred, target = _rotations()
    result = score(pred.flatten(-3).numpy(), target.flatten(-3).numpy(), protocol="amass-spl", skeleton="smpl")
    assert result["n_samples"] == 4
    assert thread_calls == [] and torch.get_num_threads() == before


@pytest.mark.parametrize(("load", "expected"), [(0.0, "all"), (1e6, 1), (0.4, "all"), (1.6, "all-2")])
def test_idle_cores_follow_the_load_average(monkeypatch, load, expected):
    cores = len(os.sched_getaffinity(0))
    monkeypatch.setattr(os, "getloadavg", lambda: (load, 0.0, 0.0))
    want = {"all": cores, "all-2": max(1, cores - 2)}.get(expected, expected)
    assert idle_cores() == want


def test_command_threads_never_exceed_torchs_setting_and_are_restored(monkeypatch):
    before = torch.get_num_threads()
    monkeypatch.setattr(os, "getloadavg", lambda: (0.0, 0.0, 0.0))  # every core idle
    with command_threads() as chosen:
        assert chosen == torch.get_num_threads() == min(before, idle_cores())
    with command_threads(fixed=1) as chosen:
        assert chosen == torch.get_num_threads() == 1
    assert torch.get_num_threads() == before


def _seen_threads(monkeypatch, module: str, argv: list[str]) -> int:
    """The thread count a command's ``run`` sees when ``main`` runs it (its work replaced by a probe)."""
    import importlib

    seen = {}
    mod = importlib.import_module(f"posecast.cli.{module}")
    monkeypatch.setattr(mod, "run", lambda args: seen.update(threads=torch.get_num_threads()) or 0)
    assert main(argv) == 0
    return seen["threads"]


def test_the_command_line_runs_a_command_on_the_idle_cores(monkeypatch, tmp_path):
    torch.set_num_threads(2)
    try:
        monkeypatch.setattr(os, "getloadavg", lambda: (float(os.cpu_count()), 0.0, 0.0))  # every core busy
        argv = ["score", "--pred", str(tmp_path / "p.npz"), "--protocol", "amass-spl"]
        assert _seen_threads(monkeypatch, "score", argv) == 1
        train = ["train", "demo/rnn", "--data", str(tmp_path), "--out", str(tmp_path / "run")]
        assert _seen_threads(monkeypatch, "train", train) == 1  # training too (issue #14 D)
        assert torch.get_num_threads() == 2  # restored for the caller of main
        assert _seen_threads(monkeypatch, "demo", ["demo", "--out", str(tmp_path / "d")]) == 1  # fixed
    finally:
        torch.set_num_threads(1)  # as tests/conftest.py sets it


@pytest.mark.parametrize("threads", [1, 2])
def test_the_train_progress_header_says_the_thread_count(tmp_path, capsys, threads):
    from posecast.training.logging import RunLogger

    before = torch.get_num_threads()
    torch.set_num_threads(threads)
    try:
        log = RunLogger(tmp_path, enabled=True, progress=True, total=20)
        log.open(0)
        for step in range(1, 21):
            log.step(step, loss=0.5, lr=1e-3, grad_norm=1.0, epoch=0, every=10)
        log.close()
    finally:
        torch.set_num_threads(before)
    lines = capsys.readouterr().err.splitlines()
    assert lines[0].endswith(f" · {threads} torch thread{'s' if threads > 1 else ''}"), lines[0]
    assert not any("torch thread" in line for line in lines[1:])
