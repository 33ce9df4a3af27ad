"""``posecast train``: train a preset (or a YAML config) with dotted overrides; ``--resume`` continues a run.

Under ``torchrun --nproc_per_node N -m posecast train ...`` every process runs this command and
DistributedDataParallel splits each batch over them; only rank 0 writes files.
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

from posecast.errors import InputError

__all__ = ["register", "run"]


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "train",
        help="train a model from a preset (posecast list presets) or a YAML config",
        description="Train PRESET_OR_YAML with dotted overrides (train.lr=5e-4 model.rnn.hidden=512). "
        "The run folder gets config.yaml, log.jsonl, checkpoints/{last,best}.pt and eval/<protocol>.json.",
    )
    p.add_argument(
        "spec",
        nargs="*",
        metavar="PRESET_OR_YAML [KEY=VALUE ...]",
        help="a preset name or a YAML file, then overrides; with --resume, overrides only",
    )
    p.add_argument("--data", default=None, metavar="STORE", help="a store made by `posecast prepare` (sets data.store)")
    p.add_argument("--out", default=None, metavar="RUN", help="the run folder")
    p.add_argument(
        "--resume",
        nargs="?",
        const=True,
        default=None,
        metavar="RUN",
        help="continue the run in RUN (or --out) from its last checkpoint",
    )
    p.add_argument("--no-eval", action="store_true", help="skip the test evaluation after training")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=run, overrides_into="spec")  # KEY=VALUE after the options joins spec


def run(args: argparse.Namespace) -> int:
    from posecast.api import train  # here: --help loads no torch
    from posecast.training.trainer import TrainingDiverged

    preset = next((item for item in args.spec if "=" not in item), None)
    overrides = [item for item in args.spec if item is not preset]
    if args.resume:
        run_dir = Path(args.resume if isinstance(args.resume, str) else (args.out or ""))
    elif preset is None or args.out is None:
        raise InputError("train needs PRESET_OR_YAML and --out RUN (or --resume RUN)")
    else:
        run_dir = Path(args.out)
    try:
        result = train(
            preset,
            overrides,
            data=args.data,
            out=run_dir,
            resume=bool(args.resume),
            evaluate=not args.no_eval,
            progress=not args.no_progress,
        )
    except TrainingDiverged as err:
        print(f"posecast train: error: {err}", file=sys.stderr)
        return 1
    if os.environ.get("RANK", "0") != "0":  # under torchrun, rank 0 reports
        return 0
    print(
        f"posecast train: {run_dir}: {result.step} steps, best validation {result.best_score:.6g} at step "
        f"{result.best_step}{' (stopped early)' if result.stopped_early else ''}"
    )
    if not args.no_eval:  # the test of the best weights, as `posecast score` prints it
        _print_test(run_dir)
    return 0


def _print_test(run_dir: Path) -> None:
    """The run's test result (``RUN/eval/<protocol>.json`` of its config's protocol), as `posecast score` prints it."""
    import yaml  # here: --help loads neither yaml nor the evaluation

    from posecast.evaluation.report import load_run
    from posecast.evaluation.tables import format_result
    from posecast.runs import RunFolder

    run = RunFolder(run_dir)
    protocol = yaml.safe_load(run.config.read_text())["eval"]["protocol"]
    if protocol == "none":  # training.config.NO_PROTOCOL (not imported: it loads the model registry)
        print("no test: eval.protocol=none (the run validated with the built-in best-of-K ADE)")
        return
    table = format_result(load_run(run_dir, protocol=protocol).result)
    print(f"test of the best weights ({run.eval(protocol)}):\n{table}", end="")
