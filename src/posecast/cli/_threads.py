"""The command line picks torch's thread count once per command, and says what it chose; the libraries never
change it.

On cores that other processes keep busy, a parallel region waits for its slowest thread to be
scheduled again: two threads on two shared cores ran the AMASS scoring 1.4–6× slower than one, and
training 4× slower (benchmarks/RESULTS.md). So a command runs with as many intra-op threads as there are
idle cores, unless ``--threads N`` or ``POSECAST_THREADS`` says otherwise (at most one a core this process
may run on: a larger count is refused). When the command has done its work it prints one line on stderr,
``posecast: 1 torch thread (1 of 2 cores idle, load 1.2)``: after the work, so that a refused input still
ends in its one error line.
"""

from __future__ import annotations

import argparse
import contextlib
import gc
import os
import sys
from dataclasses import dataclass

from posecast.cli._args import positive_int
from posecast.errors import InputError

__all__ = [
    "ENV_VAR",
    "ThreadChoice",
    "add_threads_option",
    "announce",
    "choose_threads",
    "command_threads",
    "idle_cores",
]

#: an explicit thread count for every command (``--threads`` wins over it)
ENV_VAR = "POSECAST_THREADS"


def _load_and_cores() -> tuple[float, int]:
    """The 1-minute load average and the cores this process may run on."""
    try:
        load = os.getloadavg()[0]
    except OSError:  # not available on this platform
        load = 0.0
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)
    return load, cores


def _idle(load: float, cores: int) -> int:
    """Cores less the load, rounded (0: every core busy)."""
    return max(0, int(cores - load + 0.5))


def idle_cores() -> int:
    """Cores this process may run on less the 1-minute load average (at least 1)."""
    return max(1, _idle(*_load_and_cores()))


@dataclass(frozen=True)
class ThreadChoice:
    """The thread count of a command and why: ``reason`` is the parenthesis of :meth:`line`."""

    threads: int
    reason: str

    def line(self) -> str:
        """``posecast: 1 torch thread (1 of 2 cores idle, load 1.2)``."""
        return f"posecast: {self.threads} torch thread{'s' if self.threads != 1 else ''} ({self.reason})"


def _from_env() -> int | None:
    text = os.environ.get(ENV_VAR, "").strip()
    if not text:
        return None
    # ASCII digits only: str.isdigit() also accepts "²" and other digits int() cannot read
    if not (text.isascii() and text.isdigit()) or int(text) < 1:
        raise InputError(f"environment variable {ENV_VAR}={text!r}: expected a whole number of threads, at least 1")
    return _at_most_the_cores(int(text), f"environment variable {ENV_VAR}={text}")


def _at_most_the_cores(count: int, where: str) -> int:
    """An explicit thread count, refused above the cores this process may run on: more threads than cores only
    wait for each other (see the module's note), and a count in the thousands makes torch's thread pool crash
    the process (100000: a segmentation fault)."""
    cores = _load_and_cores()[1]
    if count > cores:
        raise InputError(
            f"{where}: more torch threads than the {cores} core{'s' if cores != 1 else ''} this process may run "
            f"on; give at most {cores}"
        )
    return count


def choose_threads(option: int | None = None, *, fixed: int | None = None) -> ThreadChoice:
    """``--threads`` (``option``), else ``POSECAST_THREADS``, else the command's own count (``fixed``),
    else one per idle core, never more than torch's setting (``OMP_NUM_THREADS`` may have lowered it).
    An explicit count above the cores this process may run on is an :class:`InputError`."""
    if option is not None:
        return ThreadChoice(_at_most_the_cores(option, f"--threads {option}"), f"--threads {option}")
    env = _from_env()
    if env is not None:
        return ThreadChoice(env, f"{ENV_VAR}={env}")
    if fixed is not None:
        return ThreadChoice(fixed, "this command's own setting")
    torch = _torch()
    load, cores = _load_and_cores()
    idle, most = max(1, _idle(load, cores)), torch.get_num_threads()
    if _idle(load, cores):
        reason = f"{idle} of {cores} core{'s' if cores != 1 else ''} idle, load {load:.1f}"
    else:
        reason = f"no core idle: {cores} core{'s' if cores != 1 else ''}, load {load:.1f}"
    if most < idle:
        omp = os.environ.get("OMP_NUM_THREADS")
        reason += f", torch's setting {most}" + (f" (OMP_NUM_THREADS={omp})" if omp else "")
    return ThreadChoice(min(most, idle), reason)


def add_threads_option(p: argparse.ArgumentParser) -> None:
    """``--threads N`` on a command that computes with torch."""
    p.add_argument(
        "--threads",
        type=positive_int,
        default=None,
        metavar="N",
        help=f"torch threads for this command (default: one per idle core; or set {ENV_VAR})",
    )


@contextlib.contextmanager
def command_threads(choice: ThreadChoice):
    """Run a command on ``choice.threads`` torch threads; the setting before is restored after, for a
    caller that runs several commands."""
    torch = _torch()
    before = torch.get_num_threads()
    torch.set_num_threads(choice.threads)
    try:
        yield choice
    finally:
        torch.set_num_threads(before)


def _torch():
    """torch, imported with the cyclic garbage collector paused, its objects then frozen (``gc.freeze``).

    Importing torch makes some 165,000 objects that live as long as the process and no garbage: the
    collections that their allocation would trigger, each scanning everything made so far, cost about
    0.2 s of CPU, and every later full collection (and the one at the interpreter's exit, about 0.5 s)
    would scan them again. Frozen, they are skipped; what the command allocates is collected as usual.
    Done once, when torch is first imported.
    """
    if "torch" not in sys.modules:
        enabled = gc.isenabled()
        gc.disable()
        try:
            import torch  # noqa: F401
        finally:
            if enabled:
                gc.enable()
        gc.freeze()
    return sys.modules["torch"]


def announce(choice: ThreadChoice) -> None:
    """The one stderr line that says what the command ran on (after its work: see the module's note)."""
    print(choice.line(), file=sys.stderr)
