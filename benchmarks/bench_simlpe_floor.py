"""The least CPU the siMLPe evaluation can take with torch's CPU kernels here: its kernels timed alone.

    python benchmarks/bench_simlpe_floor.py [--windows 2683] [--rollouts 3] [--piece 64] [--repeats 3]

`posecast evaluate` of the imported siMLPe on h36m-3d-256 runs 2,683 distinct windows through 3 roll-outs of
48 blocks ``h ← h + LN(W h + b)`` on (50 coefficients, windows, 66 channels) — about 127 GFLOP of products.
This script times, on one thread (CPU seconds of this thread, the best of ``--repeats``), what no
rearrangement of posecast's code can avoid:

- ``import torch`` in a fresh interpreter, the collector paused as posecast imports it (``os.wait4`` CPU);
- the blocks' products alone, ``addmm`` on pieces of ``--piece`` windows, and their rate against a 2048²
  float32 product's (the matrix-multiply peak);
- the blocks' layer norm and residual add alone, ``torch.layer_norm`` + ``add_``, on the same pieces.

Their sum is a floor for the whole command: the data, the forward kinematics, the scoring and the
interpreter come on top (benchmarks/bench_evaluate.py measures the whole command; benchmarks/RESULTS.md).
Weights are random of the released shapes: the kernels' time does not depend on the values.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import time

import torch

S, C, BLOCKS = 50, 66, 48  # siMLPe on H3.6M: coefficients, channels (22 joints × xyz), blocks
IMPORT = "import gc; gc.disable(); import torch; gc.freeze()"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--windows", type=int, default=2683, help="distinct windows (h36m-3d-256: 2,683)")
    parser.add_argument("--rollouts", type=int, default=3, help="roll-outs a window (25 frames: 3 of 10)")
    parser.add_argument("--piece", type=int, default=64, help="windows a piece (posecast's: 64)")
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    torch.set_num_threads(1)

    imports = min(_import_cpu() for _ in range(args.repeats))
    peak = max(_peak() for _ in range(args.repeats))
    pieces = -(-args.windows // args.piece) * args.rollouts  # pieces of one piece size; the last one padded
    weights = [(torch.randn(S, S) * 0.1, torch.randn(S, 1) * 0.01) for _ in range(BLOCKS)]
    norms = [(torch.rand(C) + 0.5, torch.randn(C) * 0.1) for _ in range(BLOCKS)]
    h, y = torch.randn(S, args.piece, C), torch.empty(S, args.piece, C)
    flat_h, flat_y = h.view(S, -1), y.view(S, -1)

    def products():
        for w, b in weights:
            torch.addmm(b, w, flat_h, out=flat_y)

    def norm_and_add():
        for gamma, beta in norms:
            h.add_(torch.layer_norm(y, (C,), gamma, beta, 1e-5)).mul_(0.5)  # keep h bounded over the loop

    scale = pieces  # each loop runs one piece through the 48 blocks
    t_products = min(_cpu(products, scale) for _ in range(args.repeats))
    t_norms = min(_cpu(norm_and_add, scale) for _ in range(args.repeats))
    flops = 2 * S * S * args.piece * C * BLOCKS * pieces
    print(f"one thread, load {os.getloadavg()[0]:.2f}; {pieces} pieces of {args.piece} windows × {BLOCKS} blocks")
    print(f"import torch (collector paused)         {imports:6.2f} s CPU")
    print(
        f"the blocks' products ({flops / 1e9:.0f} GFLOP)        {t_products:6.2f} s CPU  "
        f"({flops / t_products / 1e9:.1f} GFLOP/s; peak {peak:.1f}: {flops / peak / 1e9:.2f} s)"
    )
    print(f"the blocks' layer norms + adds          {t_norms:6.2f} s CPU")
    print(f"floor of import + blocks                {imports + t_products + t_norms:6.2f} s CPU")


def _cpu(fn, times: int) -> float:
    fn()  # warm
    begin = time.thread_time()
    for _ in range(times):
        fn()
    return time.thread_time() - begin


def _peak(size: int = 2048) -> float:
    a, b = torch.randn(size, size), torch.randn(size, size)
    a @ b
    begin = time.thread_time()
    a @ b
    return 2 * size**3 / (time.thread_time() - begin) / 1e9


def _import_cpu() -> float:
    proc = subprocess.Popen([sys.executable, "-c", IMPORT], env={**os.environ, "OMP_NUM_THREADS": "1"})
    _, _, usage = os.wait4(proc.pid, 0)
    return usage.ru_utime + usage.ru_stime


if __name__ == "__main__":
    main()
