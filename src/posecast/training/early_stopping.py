"""Early stopping on a validation score (lower is better) with SPL's 1 % patience rule."""

from __future__ import annotations

import math
from dataclasses import dataclass

__all__ = ["EarlyStopping"]


@dataclass
class EarlyStopping:
    """Track the best validation score and decide when to stop.

    Every score lower than the best so far becomes the new best (and its weights the ones to
    restore), but the patience counter resets only when the score improves on the previous best
    by more than ``min_improvement`` (relative). Any other validation counts one against the
    patience; after ``patience`` such validations in a row, ``should_stop`` is true.
    # protocol: docs/training.md#the-trainer — "the patience counter resets only on an improvement of more than 1%".
    """

    patience: int = 20
    min_improvement: float = 0.01
    best: float = math.inf
    best_step: int = -1
    bad_rounds: int = 0

    def update(self, score: float, *, step: int) -> bool:
        """Record the validation ``score`` at ``step``; true if it is a new best."""
        if not math.isfinite(score):
            self.bad_rounds += 1
            return False
        if score >= self.best:
            self.bad_rounds += 1
            return False
        large = not math.isfinite(self.best) or (self.best - score) > self.min_improvement * abs(self.best)
        self.bad_rounds = 0 if large else self.bad_rounds + 1
        self.best, self.best_step = score, step
        return True

    @property
    def should_stop(self) -> bool:
        return self.patience > 0 and self.bad_rounds >= self.patience

    def state_dict(self) -> dict:
        return {
            "patience": self.patience,
            "min_improvement": self.min_improvement,
            "best": self.best,
            "best_step": self.best_step,
            "bad_rounds": self.bad_rounds,
        }

    def load_state_dict(self, state: dict) -> None:
        for key in ("best", "best_step", "bad_rounds"):
            setattr(self, key, type(getattr(self, key))(state[key]))
