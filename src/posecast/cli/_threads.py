"""The command line picks torch's thread count once per command; the libraries never change it.

On cores that other processes keep busy, a parallel region waits for its slowest thread to be
scheduled again: two threads on two shared cores ran the AMASS scoring 1.4–6× slower than one
(benchmarks/RESULTS.md). So a command runs with as many intra-op threads as there are idle cores.
"""

from __future__ import annotations

import contextlib
import logging
import os

__all__ = ["idle_cores", "command_threads"]

_log = logging.getLogger("posecast.cli")


def idle_cores() -> int:
    """Cores this process may run on less the 1-minute load average (at least 1)."""
    try:
        busy = os.getloadavg()[0]
    except OSError:  # not available on this platform
        busy = 0.0
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)
    return max(1, int(cores - busy + 0.5))


@contextlib.contextmanager
def command_threads(fixed: int | None = None):
    """Run a command with ``fixed`` torch threads, else one per idle core (never more than torch's
    setting); the setting before is restored after, for a caller that runs several commands."""
    import torch

    before, idle = torch.get_num_threads(), idle_cores()
    chosen = fixed if fixed is not None else min(before, idle)
    _log.debug("posecast: %d torch thread(s) (%d idle cores)", chosen, idle)
    torch.set_num_threads(chosen)
    try:
        yield chosen
    finally:
        torch.set_num_threads(before)
