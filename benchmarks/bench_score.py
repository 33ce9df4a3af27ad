"""Time `posecast.evaluation.score` on an AMASS-sized test set: 3,304 windows × 60 frames, all metrics.

    python benchmarks/bench_score.py [--windows 3304] [--threads 2]

Goal (issue #2): under 10 s on the 2-core development machine.
"""

from __future__ import annotations

import argparse
import time

import roma
import torch

from posecast.evaluation import score


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--windows", type=int, default=3304)
    parser.add_argument("--frames", type=int, default=60)
    parser.add_argument("--threads", type=int, default=2)
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    gen = torch.Generator().manual_seed(0)
    target = roma.random_rotmat((args.windows, args.frames, 15), dtype=torch.float32)
    noise = roma.rotvec_to_rotmat(0.1 * torch.randn(args.windows, args.frames, 15, 3, generator=gen))
    pred = (target @ noise).flatten(-3).numpy()  # (N, T, 135) as a model would write them
    target = target.flatten(-3).numpy()
    begin = time.perf_counter()
    result = score(pred, target, protocol="amass-spl", skeleton="smpl", rep="rotmat")
    elapsed = time.perf_counter() - begin
    print(f"scored {result['n_samples']} windows × {args.frames} frames (Euler, joint angle, positional, PCK) in {elapsed:.2f} s with {args.threads} threads")


if __name__ == "__main__":
    main()
