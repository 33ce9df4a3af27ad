"""Time the start of ``posecast``: every command's ``--help`` and the listings, whole process (goal: ≤ 1 s).

    PYTHONPATH=src python benchmarks/bench_startup.py [--repeat N]

Each row is the best of N runs of ``python -m posecast ...`` (wall clock, process start to exit),
and whether torch was imported; the floors are ``python -c pass`` and ``python -c "import posecast"``
(a loaded machine moves them all alike). ``list models --parameters`` imports torch on purpose.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import time

from posecast.cli import COMMAND_MODULES, command_name

# runs posecast, then says on stderr whether torch was imported (the table's last column)
_PROBE = (
    "import runpy, sys\n"
    "sys.argv = ['posecast', *sys.argv[1:]]\n"
    "try:\n"
    "    runpy.run_module('posecast', run_name='__main__')\n"
    "except SystemExit:\n"
    "    pass\n"
    "sys.stderr.write('torch' if 'torch' in sys.modules else '-')\n"
)


def _best(argv: list[str], repeat: int) -> float:
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        subprocess.run(argv, capture_output=True, env=os.environ)
        times.append(time.perf_counter() - start)
    return min(times)


def _imports_torch(words: list[str]) -> bool:
    """One more run, outside the timing, that reports whether the command imported torch."""
    done = subprocess.run([sys.executable, "-c", _PROBE, *words], capture_output=True, text=True, env=os.environ)
    return done.stderr.strip().endswith("torch")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3, help="runs of each command (the best is shown)")
    args = parser.parse_args()
    python = sys.executable
    rows = [
        ("python -c pass", _best([python, "-c", "pass"], args.repeat), False),
        ('python -c "import posecast"', _best([python, "-c", "import posecast"], args.repeat), False),
    ]
    commands = [[command_name(module), "--help"] for module in COMMAND_MODULES]
    commands += [["--help"], ["list", "models"], ["list", "protocols"], ["list", "datasets"], ["list", "presets"]]
    commands += [["list", "models", "--parameters"]]
    for words in commands:
        seconds = _best([python, "-m", "posecast", *words], args.repeat)
        rows.append((f"python -m posecast {' '.join(words)}", seconds, _imports_torch(words)))
    width = max(len(name) for name, _, _ in rows)
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(f"best of {args.repeat}, load average {load:.1f}, {os.cpu_count()} cores")
    print(f"{'command':<{width}}  {'seconds':>7}  torch")
    for name, seconds, torch_seen in rows:
        print(f"{name:<{width}}  {seconds:7.2f}  {'yes' if torch_seen else 'no'}")


if __name__ == "__main__":
    main()
