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
from posecast.fileio import check_writable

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
    from posecast.training.experiment import train_experiment
    from posecast.training.trainer import TrainingDiverged

    run_dir, cfg = _resolve(args)
    try:
        result = train_experiment(
            cfg, run_dir=run_dir, resume=bool(args.resume), evaluate=not args.no_eval, progress=not args.no_progress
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
    return 0


def _resolve(args: argparse.Namespace):
    """The run folder and the experiment config (a fresh one, or the stored one when resuming)."""
    from posecast.config import apply_overrides, config_from_dict, load_config
    from posecast.training.checkpoint import load_checkpoint
    from posecast.training.trainer import CHECKPOINT_FORMAT

    preset = next((item for item in args.spec if "=" not in item), None)
    overrides = [item for item in args.spec if item is not preset]
    if args.data is not None:
        overrides.append(f"data.store={Path(args.data).resolve()}")
    if args.resume:
        run_dir = Path(args.resume if isinstance(args.resume, str) else (args.out or ""))
        last = run_dir / "checkpoints" / "last.pt"
        if not last.is_file():
            raise InputError(f"{last}: nothing to resume (give the run folder: --resume RUN)")
        ckpt = load_checkpoint(last, format=CHECKPOINT_FORMAT)
        if not isinstance(ckpt.get("config"), dict):
            raise InputError(f"{last}: not a training checkpoint (no stored config); nothing to resume")
        try:
            stored = config_from_dict(ckpt["config"])
        except InputError as err:
            raise InputError(f"{last}: {err}") from None
        if preset is None:
            return run_dir, apply_overrides(stored, overrides)
        cfg = load_config(preset, overrides)
        changed = _changed_keys(stored.to_dict(), cfg.to_dict()) - _MAY_CHANGE_ON_RESUME
        if changed:
            raise InputError(
                f"{run_dir}: the run was trained with other values of {', '.join(sorted(changed))}; "
                "resume with the same preset and overrides (or with overrides only)"
            )
        return run_dir, cfg
    if preset is None or args.out is None:
        raise InputError("train needs PRESET_OR_YAML and --out RUN (or --resume RUN)")
    run_dir = Path(args.out)
    check_writable(run_dir, folder=True, what="run folder")
    if (run_dir / "checkpoints" / "last.pt").is_file():
        raise InputError(f"{run_dir}: holds a run already; continue it with --resume {run_dir} or choose another --out")
    return run_dir, load_config(preset, overrides)


# keys a resumed run may change: where the data lies, how long to train, how to report
_MAY_CHANGE_ON_RESUME = {"data.store", "train.max_steps", "train.log_every", "train.num_workers", "train.device"}


def _changed_keys(old: dict, new: dict, prefix: str = "") -> set[str]:
    keys = set()
    for key in old.keys() | new.keys():
        a, b = old.get(key), new.get(key)
        if isinstance(a, dict) and isinstance(b, dict):
            keys |= _changed_keys(a, b, f"{prefix}{key}.")
        elif a != b:
            keys.add(f"{prefix}{key}")
    return keys
