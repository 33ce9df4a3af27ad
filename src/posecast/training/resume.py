"""The resume policy: which run a resume continues, and which config keys it may change.

A resumed run must be the same experiment: only where the data lies, how long to train and how to
report may differ from the config stored in the run's last checkpoint.
"""

from __future__ import annotations

import os

from posecast.errors import InputError
from posecast.fileio import LockedError, load_torch_file, lock_holder
from posecast.runs import RunFolder
from posecast.training.config import ExperimentConfig
from posecast.training.trainer import CHECKPOINT_FORMAT

__all__ = ["MAY_CHANGE_ON_RESUME", "stored_config", "check_resume", "changed_keys"]

#: keys a resumed run may change: where the data lies, how long to train, how to report
MAY_CHANGE_ON_RESUME = frozenset(
    {"data.store", "train.max_steps", "train.log_every", "train.num_workers", "train.device"}
)


def stored_config(run_dir: str | os.PathLike) -> dict:
    """The config (as a dict) that ``run_dir``'s last checkpoint was trained with. Nothing to resume is an
    :class:`InputError` that says why: another process trains the run now (its ``.lock`` is held), the run was
    interrupted before its first checkpoint (a ``config.yaml`` or ``log.jsonl`` but no ``last.pt``), or the
    folder holds no run."""
    run = RunFolder(run_dir)
    holder = lock_holder(run.lock)
    if holder is not None:
        raise LockedError(
            f"{run.path}: another posecast process ({holder}) is training this run now; wait for it to finish, "
            f"then resume (lock file {run.lock})"
        )
    last = run.last
    if not last.is_file():
        if run.config.is_file() or run.log.is_file():
            raise InputError(
                f"{run.path}: the run was interrupted before its first checkpoint (no {last.relative_to(run.path)}): "
                f"nothing to resume; train it afresh into this folder (--out {run.path})"
            )
        raise InputError(f"{last}: nothing to resume (give the run folder: --resume RUN)")
    ckpt = load_torch_file(last, format=CHECKPOINT_FORMAT)
    if not isinstance(ckpt.get("config"), dict):
        raise InputError(f"{last}: not a training checkpoint (no stored config); nothing to resume")
    return ckpt["config"]


def check_resume(run_dir: str | os.PathLike, stored: ExperimentConfig, cfg: ExperimentConfig) -> None:
    """Refuse to continue ``run_dir`` (trained with ``stored``) under a ``cfg`` that is another experiment."""
    changed = changed_keys(stored.to_dict(), cfg.to_dict()) - MAY_CHANGE_ON_RESUME
    if changed:
        raise InputError(
            f"{run_dir}: the run was trained with other values of {', '.join(sorted(changed))}; "
            f"a resume may change only {', '.join(sorted(MAY_CHANGE_ON_RESUME))}"
        )


def changed_keys(old: dict, new: dict, prefix: str = "") -> set[str]:
    """The dotted keys whose values differ between two nested dicts (a key missing on one side included)."""
    keys = set()
    for key in old.keys() | new.keys():
        a, b = old.get(key), new.get(key)
        if isinstance(a, dict) and isinstance(b, dict):
            keys |= changed_keys(a, b, f"{prefix}{key}.")
        elif a != b:
            keys.add(f"{prefix}{key}")
    return keys
