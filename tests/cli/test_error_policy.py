"""The CLI's error policy: failures caused by input or environment are one line and exit 2; a bug in
posecast keeps its traceback; Ctrl-C is one line and exit 130 wherever it lands; ``main`` leaves the process's
state (warning format, torch threads) as it found it."""

from __future__ import annotations

import errno
import signal
import subprocess
import sys
import time
import warnings

import pytest

from posecast import cli


def _failing(monkeypatch, exc: BaseException) -> None:
    from posecast.cli import list_cmd

    def run(args):
        raise exc

    monkeypatch.setattr(list_cmd, "run", run)


@pytest.mark.parametrize(
    "exc, expected",
    [
        (
            OSError(errno.ENOSPC, "No space left on device", "/data/out.bin"),
            "posecast list: error: /data/out.bin: No space left on device",
        ),
        (PermissionError(errno.EACCES, "Permission denied", "/etc/x"), "/etc/x: Permission denied"),
        (UnicodeDecodeError("utf-8", b"\xff", 0, 1, "invalid start byte"), "not UTF-8 text"),
        (RecursionError("maximum recursion depth exceeded"), "nested too deeply"),
        (MemoryError(), "out of memory"),
        (
            RuntimeError(
                "[enforce fail at alloc_cpu.cpp:127] DefaultCPUAllocator: can't allocate memory: "
                "you tried to allocate 4 bytes"
            ),
            "out of memory (an input or a config is too large for this machine): you tried to allocate 4 bytes",
        ),
    ],
)
def test_environment_failures_are_one_line(monkeypatch, capsys, exc, expected):
    _failing(monkeypatch, exc)
    assert cli.main(["list", "models"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and expected in err, err


@pytest.mark.parametrize("exc", [KeyError("oops"), RuntimeError("a real bug"), TypeError("unsupported operand")])
def test_bugs_keep_their_traceback(monkeypatch, exc):
    _failing(monkeypatch, exc)
    with pytest.raises(type(exc)):
        cli.main(["list", "models"])


def test_usage_errors_are_one_line(capsys):
    assert cli.main(["score", "--protocol"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("posecast score: error: argument --protocol")
    assert cli.main(["list", "--help"]) == 0


def _state():
    import torch

    return warnings.formatwarning, warnings.showwarning, list(warnings.filters), torch.get_num_threads()


@pytest.mark.parametrize(
    "argv", [["list", "protocols"], ["score", "--protocol", "amass-spl", "--pred", "missing.npz"], ["score", "--help"]]
)
def test_main_leaves_the_process_as_it_found_it(argv, capsys):
    """A caller that runs commands in-process keeps its warning format, filters and torch thread count."""
    before = _state()
    cli.main(argv)
    assert _state() == before
    assert "posecast: warning" not in warnings.formatwarning("x", UserWarning, "f.py", 1)


def test_main_formats_warnings_as_one_line_while_a_command_runs(monkeypatch, capsys):
    from posecast.cli import list_cmd

    seen = {}
    monkeypatch.setattr(
        list_cmd, "run", lambda args: seen.update(text=warnings.formatwarning("m", UserWarning, "f", 1))
    )
    assert cli.main(["list", "models"]) == 0
    assert seen["text"] == "posecast: warning: m\n"


def _interrupt(*args, **kwargs):
    raise KeyboardInterrupt


#: where Ctrl-C lands → how the test makes it land there
INTERRUPTS = {
    "importing-the-command": lambda mp: mp.setattr(cli.importlib, "import_module", _interrupt),
    "loading-torch-for-the-thread-count": lambda mp: mp.setattr(cli, "choose_threads", _interrupt),
    "running-the-command": lambda mp: _failing(mp, KeyboardInterrupt()),
}


@pytest.mark.parametrize("where", INTERRUPTS)
def test_ctrl_c_is_one_line_and_exit_130_wherever_it_lands(where, monkeypatch, capsys):
    """Exit 130 (128 + SIGINT) is what a shell reports for a process that SIGINT ended; no traceback."""
    before = _state()
    INTERRUPTS[where](monkeypatch)
    argv = ["score", "--protocol", "amass-spl", "--pred", "p.npz"] if "torch" in where else ["list", "models"]
    assert cli.main(argv) == 130
    err = capsys.readouterr().err
    assert err.splitlines() == [f"posecast {argv[0]}: interrupted"], err
    monkeypatch.undo()
    assert _state() == before


def test_ctrl_c_while_the_command_line_itself_imports(tmp_path):
    """``python -m posecast`` and the ``posecast`` script (``posecast.__main__:run``): Ctrl-C before ``main`` runs."""
    code = (
        "import sys\n"
        "class Stop:\n"
        "    def find_spec(self, name, path=None, target=None):\n"
        "        if name == 'posecast.cli':\n"
        "            raise KeyboardInterrupt\n"
        "sys.meta_path.insert(0, Stop())\n"
        "sys.argv = ['posecast', 'list', 'models']\n"
        "import runpy\n"
        "runpy.run_module('posecast', run_name='__main__')\n"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, cwd=tmp_path)
    assert proc.returncode == 130 and proc.stderr == "posecast: interrupted\n", proc.stderr
    script = subprocess.run(
        [
            sys.executable,
            "-c",
            code.replace(
                "runpy.run_module('posecast', run_name='__main__')",
                "from posecast.__main__ import run; sys.exit(run())",
            ),
        ],
        capture_output=True,
        text=True,
        timeout=120,
        cwd=tmp_path,
    )
    assert script.returncode == 130 and script.stderr == "posecast: interrupted\n", script.stderr


def test_ctrl_c_in_a_real_process_while_it_starts(tmp_path):
    """SIGINT a second after start (loading torch, or already working): exit 130 and one line, as a shell sees it."""
    argv = [sys.executable, "-m", "posecast", "baseline", "zero-velocity", "--protocol", "amass-spl"]
    proc = subprocess.Popen(
        [*argv, "--data", "synthetic"], cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE
    )
    time.sleep(1.0)
    if proc.poll() is not None:
        pytest.skip("the command ended before the signal")
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    text = err.decode()
    if proc.returncode == 0 and "interrupted" not in text:  # it ended between poll() and the signal (a warm machine)
        pytest.skip("the command ended before the signal landed")
    # 130, or ended by SIGINT itself (CPython does that where the interrupt landed inside an extension's own run
    # of Python code, torch's import): a shell reports both as 130
    assert proc.returncode in (130, -signal.SIGINT) and "Traceback" not in text, (proc.returncode, text)
    assert text.splitlines() == ["posecast baseline: interrupted"], text
