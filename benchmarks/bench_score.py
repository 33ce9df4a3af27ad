"""Time `posecast.evaluation.score` on an AMASS-sized test set: 3,304 windows × 60 frames, all metrics.

    python benchmarks/bench_score.py [--windows 3304] [--threads N]
    python benchmarks/bench_score.py --process [--repeats 3] [--busy 1]

Goal (issue #2): under 10 s on the 2-core development machine. ``--process`` (issue #9 D) writes
the same input to an .npz once and times ``python -m posecast score`` as a whole process under
``/usr/bin/time`` (start-up included; wall seconds and peak RSS), ``--busy N`` with N CPU-bound
processes running beside it (cores shared with other jobs).
"""

from __future__ import annotations

import argparse
import time

import roma
import torch

from posecast.cli._threads import idle_cores
from posecast.evaluation import score


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--windows", type=int, default=3304)
    parser.add_argument("--frames", type=int, default=60)
    parser.add_argument("--threads", type=int, default=None, help="torch threads (default: the idle cores, as the CLI)")
    parser.add_argument("--process", action="store_true", help="time `python -m posecast score` as a whole process")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--busy", type=int, default=0, help="CPU-bound processes to run beside it")
    parser.add_argument("--npz", default="benchmarks/out/score_input.npz")
    args = parser.parse_args()
    torch.set_num_threads(args.threads or min(torch.get_num_threads(), idle_cores()))
    torch.manual_seed(0)  # random_rotmat draws from the global generator
    gen = torch.Generator().manual_seed(0)
    target = roma.random_rotmat((args.windows, args.frames, 15), dtype=torch.float32)
    noise = roma.rotvec_to_rotmat(0.1 * torch.randn(args.windows, args.frames, 15, 3, generator=gen))
    pred = (target @ noise).flatten(-3).numpy()  # (N, T, 135) as a model would write them
    target = target.flatten(-3).numpy()
    if args.process:
        _time_process(pred, target, args)
        return
    begin = time.perf_counter()
    result = score(pred, target, protocol="amass-spl", skeleton="smpl", rep="rotmat")
    elapsed = time.perf_counter() - begin
    print(
        f"scored {result['n_samples']} windows × {args.frames} frames (Euler, joint angle, positional, PCK) "
        f"in {elapsed:.2f} s with {torch.get_num_threads()} threads"
    )


def _time_process(pred, target, args) -> None:
    import multiprocessing
    import os
    import re
    import subprocess
    import sys

    import numpy as np

    os.makedirs(os.path.dirname(args.npz) or ".", exist_ok=True)
    np.savez(args.npz, pred=pred, target=target)
    busy = [multiprocessing.Process(target=_spin, daemon=True) for _ in range(args.busy)]
    for proc in busy:
        proc.start()
    command = [
        "/usr/bin/time",
        "-f",
        "%e %M",
        sys.executable,
        "-m",
        "posecast",
        "score",
        "--protocol",
        "amass-spl",
        "--pred",
        args.npz,
    ]
    try:
        for i in range(args.repeats):
            done = subprocess.run(command, capture_output=True, text=True, check=True)
            wall, rss_kb = re.findall(r"([0-9.]+) ([0-9]+)\s*$", done.stderr)[-1]
            print(
                f"run {i + 1}: {float(wall):.2f} s wall, peak RSS {int(rss_kb) / 1024:.0f} MB, "
                f"{args.busy} busy processes beside it"
            )
    finally:
        for proc in busy:
            proc.terminate()


def _spin() -> None:
    while True:
        pass


if __name__ == "__main__":
    main()
