"""``posecast demo``: the main job on built-in synthetic data — train RNN-SPL and RNN, compare them with
zero-velocity under the amass-spl protocol, write a report. Needs no download."""

from __future__ import annotations

import argparse
import sys

from posecast.cli._args import nonnegative_int, positive_int

__all__ = ["register", "run"]


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "demo",
        help="train and compare RNN-SPL, RNN and zero-velocity on built-in synthetic data (no download)",
        description="Generate synthetic SMPL motion into DIR/data, train the presets demo/rnn-spl and demo/rnn into "
        "DIR/runs/{rnn-spl,rnn}, score them and zero-velocity with the amass-spl protocol (RUN/eval/amass-spl.json) "
        "and write DIR/report/report.md with tables, PCK and error curves and an animation of one test window. "
        "About two minutes on two CPU cores; deterministic for a seed.",
    )
    p.add_argument("--out", default="posecast-demo", metavar="DIR", help="output folder (default: ./posecast-demo)")
    p.add_argument(
        "--steps",
        type=positive_int,
        default=None,
        metavar="N",
        help="training steps of each model (default: the presets' train.max_steps)",
    )
    p.add_argument(
        "--seed", type=nonnegative_int, default=0, metavar="S", help="seed of the data and of training (default: 0)"
    )
    p.add_argument(
        "--force",
        action="store_true",
        help="reuse a non-empty DIR: its data, runs and report are replaced once the new ones are complete",
    )
    p.add_argument("--no-progress", action="store_true", help="no training progress bars")
    # one torch thread: the demo's models are so small that a second thread gains little, on a busy
    # machine OpenMP's waiting threads made training steps 2–4 times slower, and one thread gives the
    # same numbers on machines with different core counts
    p.set_defaults(func=run, torch_threads=1)


def run(args: argparse.Namespace) -> int:
    from posecast.demo import run_demo  # here: --help loads no torch
    from posecast.training.trainer import TrainingDiverged

    progress = not args.no_progress and sys.stderr.isatty()
    try:
        run_demo(args.out, steps=args.steps, seed=args.seed, force=args.force, progress=progress)
    except TrainingDiverged as err:
        print(f"posecast demo: error: {err}", file=sys.stderr)
        return 1
    return 0
