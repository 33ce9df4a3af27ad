"""Time ``posecast prepare amass`` on the ACCAD subset (goal: under 60 s on a 2-core machine).

    python benchmarks/bench_prepare.py [--raw DIR] [--repeat N]

Prints one line per run and the best time; the output store goes to a temporary folder.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

from posecast.data.prepare import prepare
from posecast.data.store import MotionStore

DEFAULT_RAW = Path(__file__).resolve().parents[1].parent / "shared" / "datasets" / "amass_accad_body66"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--raw", type=Path, default=DEFAULT_RAW, help="the amass_accad_body66 folder")
    parser.add_argument("--repeat", type=int, default=3, help="runs (the first one may read a cold disk cache)")
    args = parser.parse_args()
    if not args.raw.is_dir():
        raise SystemExit(f"{args.raw}: not found (pass --raw)")
    times = []
    with tempfile.TemporaryDirectory() as tmp:
        for run in range(args.repeat):
            started = time.perf_counter()
            report = prepare("amass", raw=args.raw, out=Path(tmp) / "accad", progress=False)
            elapsed = time.perf_counter() - started
            store = MotionStore.open(report.out)
            frames = int(store.lengths.sum())
            times.append(elapsed)
            print(
                f"run {run + 1}: {elapsed:.2f} s  ({report.files} files -> {len(store)} sequences, "
                f"{frames} frames at 60 fps)"
            )
    print(
        f"prepare amass (ACCAD subset): best {min(times):.2f} s, first {times[0]:.2f} s over {len(times)} runs "
        "(goal < 60 s)"
    )


if __name__ == "__main__":
    main()
