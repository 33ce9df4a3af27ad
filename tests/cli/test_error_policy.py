"""The CLI's error policy: failures caused by input or environment are one line and exit 2; a bug in
posecast keeps its traceback."""

from __future__ import annotations

import errno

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
