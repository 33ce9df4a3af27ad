"""A run folder: the one place that spells where a run keeps its config, log, checkpoints and results.

``RUN/config.yaml`` (the resolved config), ``RUN/log.jsonl`` (steps, validations, events),
``RUN/checkpoints/last.pt`` (everything a resume needs), ``RUN/checkpoints/best.pt`` (the best
validated weights), ``RUN/eval/<protocol>.json`` (test results), ``RUN/tensorboard`` (scalars, where
TensorBoard is installed) and ``RUN/.lock`` (held by the process that trains into it).
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

from posecast.errors import InputError

__all__ = ["RunFolder"]


def _within(*parts: str) -> property:
    """A path inside the run folder, as a read-only attribute: each name is spelled here once."""
    return property(lambda self: self.path.joinpath(*parts), doc=f"``RUN/{'/'.join(parts)}``")


@dataclass(frozen=True)
class RunFolder:
    path: Path

    def __post_init__(self):
        object.__setattr__(self, "path", Path(self.path))  # a str or any os.PathLike given

    @classmethod
    def of_checkpoint(cls, checkpoint: str | os.PathLike) -> RunFolder | None:
        """The run folder a checkpoint file lies in (``RUN/checkpoints/best.pt`` → ``RUN``), else None."""
        checkpoint = Path(checkpoint)
        if checkpoint.suffix == ".pt" and checkpoint.parent.name == "checkpoints":
            return cls(checkpoint.parent.parent)
        return None

    config = _within("config.yaml")
    log = _within("log.jsonl")
    checkpoints = _within("checkpoints")
    last = _within("checkpoints", "last.pt")
    best = _within("checkpoints", "best.pt")
    evals = _within("eval")
    tensorboard = _within("tensorboard")
    lock = _within(".lock")

    def eval(self, protocol: str) -> Path:
        return self.evals / f"{protocol}.json"

    def eval_files(self) -> list[Path]:
        """The test results written so far, by protocol name."""
        return sorted(self.evals.glob("*.json")) if self.evals.is_dir() else []

    @property
    def folders(self) -> tuple[Path, Path, Path]:
        """The folders a run writes into, the run folder last (so that emptied ones can go inside out)."""
        return self.checkpoints, self.evals, self.path

    def is_run(self) -> bool:
        """Whether the folder holds weights (a trained, imported or killed-after-its-first-checkpoint run)."""
        return self.best.is_file() or self.last.is_file()

    def best_or_last(self) -> Path:
        """The checkpoint a run's user means: the best validated weights, else the last ones."""
        for candidate in (self.best, self.last):
            if candidate.is_file():
                return candidate
        raise InputError(f"{self.path}: no checkpoints/best.pt or checkpoints/last.pt in this run folder")
