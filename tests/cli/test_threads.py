"""torch's thread count is the command line's choice (once per command); the metric library never changes it."""

from __future__ import annotations

import argparse
import os

import numpy as np
import pytest
import roma
import torch

from posecast.cli import _WITHOUT_TORCH, COMMAND_MODULES, build_parser, command_name, main
from posecast.cli._threads import ENV_VAR, choose_threads, command_threads, idle_cores
from posecast.errors import InputError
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
    with command_threads(choose_threads()) as choice:
        assert choice.threads == torch.get_num_threads() == min(before, idle_cores())
    with command_threads(choose_threads(fixed=1)) as choice:
        assert choice.threads == torch.get_num_threads() == 1
    assert torch.get_num_threads() == before


@pytest.fixture
def two_cores(monkeypatch):
    """A machine of two cores whose load average the test sets (``two_cores(1.2)``), torch set to 2 threads."""
    monkeypatch.setattr(os, "sched_getaffinity", lambda pid: {0, 1})
    monkeypatch.delenv(ENV_VAR, raising=False)
    before = torch.get_num_threads()
    torch.set_num_threads(2)
    yield lambda load: monkeypatch.setattr(os, "getloadavg", lambda: (load, 0.0, 0.0))
    torch.set_num_threads(before)


@pytest.mark.parametrize(
    ("load", "line"),
    [
        (0.0, "posecast: 2 torch threads (2 of 2 cores idle, load 0.0)"),
        (1.2, "posecast: 1 torch thread (1 of 2 cores idle, load 1.2)"),
        (2.3, "posecast: 1 torch thread (no core idle: 2 cores, load 2.3)"),  # never fewer than one
        (7.5, "posecast: 1 torch thread (no core idle: 2 cores, load 7.5)"),
    ],
)
def test_the_choice_says_how_many_cores_were_idle(two_cores, load, line):
    two_cores(load)
    assert choose_threads().line() == line


def test_torchs_own_lower_setting_is_kept_and_said(two_cores, monkeypatch):
    two_cores(0.0)
    torch.set_num_threads(1)
    monkeypatch.setenv("OMP_NUM_THREADS", "1")
    assert choose_threads().line() == (
        "posecast: 1 torch thread (2 of 2 cores idle, load 0.0, torch's setting 1 (OMP_NUM_THREADS=1))"
    )


def test_an_explicit_count_wins_and_says_where_it_came_from(two_cores, monkeypatch):
    two_cores(1e6)  # busy: the idle rule would say 1
    assert choose_threads(2).line() == "posecast: 2 torch threads (--threads 2)"
    monkeypatch.setenv(ENV_VAR, "2")
    assert choose_threads().line() == f"posecast: 2 torch threads ({ENV_VAR}=2)"
    assert choose_threads(fixed=1).threads == 2  # the user's variable over a command's own setting
    assert choose_threads(1).threads == 1  # the option over the variable


@pytest.mark.parametrize("count", ["3", "100000", "9" * 20])
def test_an_explicit_count_above_the_cores_is_refused(two_cores, monkeypatch, count):
    """More threads than cores only wait for each other, and 100000 crashed torch's thread pool."""
    with pytest.raises(InputError, match=f"--threads {count}: more torch threads than the 2 cores"):
        choose_threads(int(count))
    monkeypatch.setenv(ENV_VAR, count)
    with pytest.raises(InputError, match=f"{ENV_VAR}={count}: more torch threads than the 2 cores"):
        choose_threads()


@pytest.mark.parametrize("text", ["²", "١", "2.5", "-1", "0", "two"])
def test_a_variable_that_is_no_whole_ascii_number_is_refused(two_cores, monkeypatch, text):
    monkeypatch.setenv(ENV_VAR, text)
    with pytest.raises(InputError, match="expected a whole number of threads"):
        choose_threads()


def _score_file(tmp_path):
    pred, target = _rotations()
    path = tmp_path / "p.npz"
    np.savez(path, pred=pred.flatten(-3).numpy(), target=target.flatten(-3).numpy())
    return ["score", "--pred", str(path), "--protocol", "amass-spl", "--skeleton", "smpl"]


def test_a_computing_command_says_its_choice_once_after_its_work(two_cores, tmp_path, capsys):
    two_cores(1.2)
    assert main(_score_file(tmp_path)) == 0
    captured = capsys.readouterr()
    assert captured.err.splitlines() == ["posecast: 1 torch thread (1 of 2 cores idle, load 1.2)"]
    assert captured.out  # the table went to stdout
    assert main([*_score_file(tmp_path), "--threads", "2"]) == 0
    assert capsys.readouterr().err.splitlines() == ["posecast: 2 torch threads (--threads 2)"]


def test_a_refused_input_ends_in_its_one_error_line_without_the_choice(two_cores, tmp_path, capsys, monkeypatch):
    two_cores(0.0)
    argv = ["score", "--pred", str(tmp_path / "missing.npz"), "--protocol", "amass-spl"]
    assert main(argv) == 2
    assert len(capsys.readouterr().err.splitlines()) == 1
    monkeypatch.setenv(ENV_VAR, "many")
    assert main(_score_file(tmp_path)) == 2
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 1 and f"{ENV_VAR}='many'" in err[0] and "whole number" in err[0], err


def test_a_listing_says_nothing_of_threads(capsys):
    assert main(["list", "protocols"]) == 0
    assert "torch thread" not in capsys.readouterr().err


@pytest.mark.parametrize("progress", [[], ["--no-progress"]])
def test_train_says_its_choice_with_and_without_progress(two_cores, tmp_path, capsys, monkeypatch, progress):
    import posecast.cli.train as train_cli

    two_cores(1.2)
    monkeypatch.setattr(train_cli, "run", lambda args: 0)
    argv = ["train", "demo/rnn", "--data", str(tmp_path), "--out", str(tmp_path / "run"), *progress]
    assert main(argv) == 0
    assert capsys.readouterr().err.splitlines() == ["posecast: 1 torch thread (1 of 2 cores idle, load 1.2)"]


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
        assert _seen_threads(monkeypatch, "train", train) == 1  # training too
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


@pytest.mark.parametrize("module", COMMAND_MODULES)
def test_every_computing_command_takes_threads(module):
    name = command_name(module)
    parser = build_parser(name)
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction)).choices[name]
    assert ("--threads" in sub._option_string_actions) == (name not in _WITHOUT_TORCH), name


def test_the_command_lines_torch_import_runs_no_collection_and_freezes_its_objects():
    """torch's import makes some 165,000 long-lived objects: the command line imports it with the cyclic collector
    paused (hundreds of collections otherwise) and freezes them, so that later collections skip them; the
    collector is left as it was (enabled, or disabled by the caller)."""
    import subprocess
    import sys

    code = (
        "import gc, sys\n"
        "from posecast.cli._threads import ThreadChoice, command_threads\n"
        "if sys.argv[1] == 'off': gc.disable()\n"
        "collections = []\n"
        "gc.callbacks.append(lambda phase, info: phase == 'start' and collections.append(info))\n"
        "with command_threads(ThreadChoice(1, 'test')): pass\n"
        "print(len(collections), gc.isenabled(), gc.get_freeze_count())\n"
    )
    for state, enabled in (("on", "True"), ("off", "False")):
        out = subprocess.run([sys.executable, "-c", code, state], capture_output=True, text=True, check=True)
        collections, still, frozen = out.stdout.split()
        assert int(collections) == 0 and still == enabled and int(frozen) > 50_000, out.stdout
