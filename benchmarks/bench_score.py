"""Time `posecast.evaluation.score` on an AMASS-sized test set: 3,304 windows × 60 frames, all metrics.

    python benchmarks/bench_score.py [--windows 3304] [--threads N]
    python benchmarks/bench_score.py --process [--repeats 3] [--busy 1]
    python benchmarks/bench_score.py --process --original SPL_CHECKOUT [--original-python PY]

Goal (issue #2): under 10 s on the 2-core development machine. ``--process`` (issue #9 D) writes
the same input to an .npz once and times ``python -m posecast score`` as a whole process under
``/usr/bin/time`` (start-up included; wall seconds and peak RSS), ``--busy N`` with N CPU-bound
processes running beside it (cores shared with other jobs). ``--original SPL_CHECKOUT`` (issue #14 D)
also times the original SPL metric code (eth-ait/spl's ``metrics/motion_metrics.py`` ``MetricsEngine``
with its ``SMPLForwardKinematics``, numpy + cv2, test batches of 256 as its ``spl/evaluation.py``) on
the same ``.npz`` the same way, alternating with posecast; its checkout is never part of this repository
and ``--original-python`` is an interpreter with its dependencies (opencv-python-headless,
numpy-quaternion; TensorFlow is stubbed: the engine uses it only for TensorBoard summaries).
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
    parser.add_argument("--original", default=None, help="a checkout of eth-ait/spl: time its metric code beside")
    parser.add_argument("--original-python", default=None, help="the interpreter for --original (default: this one)")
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
        "%e %U %S %M",
        sys.executable,
        "-m",
        "posecast",
        "score",
        "--protocol",
        "amass-spl",
        "--pred",
        args.npz,
    ]
    commands = {"posecast": command}
    if args.original:
        original = [args.original_python or sys.executable, "-c", _ORIGINAL, args.original, args.npz]
        commands["original"] = ["/usr/bin/time", "-f", "%e %U %S %M", *original]
    try:
        for i in range(args.repeats):
            for name, cmd in commands.items():
                load = os.getloadavg()[0]
                done = subprocess.run(cmd, capture_output=True, text=True, check=True)
                wall, user, system, rss_kb = re.findall(r"([0-9.]+) ([0-9.]+) ([0-9.]+) ([0-9]+)\s*$", done.stderr)[-1]
                print(
                    f"run {i + 1} {name}: {float(wall):.2f} s wall ({float(user) + float(system):.2f} s CPU), "
                    f"peak RSS {int(rss_kb):,} KB "
                    f"({int(rss_kb) / 1024:.0f} MiB), load {load:.2f} at start, {args.busy} busy processes beside it"
                )
                if i == 0:
                    print("\n".join(done.stdout.strip().splitlines()[-6:]))
    finally:
        for proc in busy:
            proc.terminate()


# The original's evaluation loop (spl/evaluation.py): MetricsEngine on test batches of 256, its table at the end.
_ORIGINAL = """
import sys, types
import numpy as np
sys.path.insert(0, sys.argv[1])
sys.modules["tensorflow"] = types.ModuleType("tensorflow")  # only its TensorBoard summaries use it
from common.constants import Constants as C
from metrics.motion_metrics import MetricsEngine
from visualization.fk import SMPLForwardKinematics
data = np.load(sys.argv[2])
pred, targ = data["pred"], data["target"]
lengths = [x for x in C.METRIC_TARGET_LENGTHS_AMASS if x <= pred.shape[1]]
engine = MetricsEngine(SMPLForwardKinematics(), lengths, force_valid_rot=True, rep="rotmat",
                       pck_threshs=C.METRIC_PCK_THRESHS)
engine.reset()
for i in range(0, len(pred), 256):
    engine.compute_and_aggregate(pred[i:i + 256], targ[i:i + 256])
print(engine.get_summary_string_all(engine.get_final_metrics(), lengths, C.METRIC_PCK_THRESHS))
"""


def _spin() -> None:
    while True:
        pass


if __name__ == "__main__":
    main()
