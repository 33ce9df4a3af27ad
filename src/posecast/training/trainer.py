"""The optimisation loop: Adam, decayed learning rate, gradient clipping, validation, early stopping.

The trainer knows nothing of datasets or model names. It reads batches from a *batch source*
(``next_batch() -> (seed, target)`` and ``state_dict``/``load_state_dict``), calls the model's
``forward(seed, target) -> ModelOutput`` and minimises ``loss_fn(pred, target) + extra_loss`` (``pred`` need
not be frames: only the loss reads it); a model's ``loss_terms`` (a dict of floats) are logged beside the loss.
Everything a bit-exact resume needs (weights, optimiser, step, random states, sampler position,
early-stopping state, the weights' moving average) goes into the run's last checkpoint; the best validation
into its best one (``posecast.runs.RunFolder``). With ``train.ema`` the average of the weights
(:class:`~posecast.training.ema.WeightAverage`) is the model: it is validated, its weights are every
checkpoint's ``"model"`` (what a forecaster loads) and the trained ones ride in the last checkpoint's
``"train"`` section.
"""

from __future__ import annotations

import contextlib
import math
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Protocol

import torch
from torch import nn

from posecast.errors import InputError
from posecast.fileio import load_torch_file, save_torch_file
from posecast.forecaster import FORECASTER_FORMAT
from posecast.models import check_finite_weights
from posecast.runs import RunFolder
from posecast.training.checkpoint import capture_rng_state, restore_rng_state
from posecast.training.config import TrainConfig
from posecast.training.distributed import DistInfo, broadcast_float
from posecast.training.early_stopping import EarlyStopping
from posecast.training.ema import WeightAverage
from posecast.training.logging import RunLogger
from posecast.training.schedules import learning_rate

__all__ = ["Trainer", "TrainingDiverged", "FitResult", "BatchSource", "CHECKPOINT_FORMAT"]

CHECKPOINT_FORMAT = FORECASTER_FORMAT  # one format: Forecaster.load reads training checkpoints as they are


class TrainingDiverged(RuntimeError):
    """The loss or the gradient norm became NaN or Inf; the last good checkpoint is kept."""


class BatchSource(Protocol):
    def next_batch(self) -> tuple[torch.Tensor, torch.Tensor]: ...
    def state_dict(self) -> dict: ...
    def load_state_dict(self, state: dict) -> None: ...


@dataclass(frozen=True)
class FitResult:
    step: int
    best_score: float
    best_step: int
    stopped_early: bool


def _adam(model: nn.Module, *, lr: float, weight_decay: float) -> torch.optim.Adam:
    """Adam with the default betas; ``weight_decay`` is its L2 term (torch.optim.Adam, as siMLPe uses it),
    not AdamW's. The fused kernel where the parameters' device has one (a CPU from PyTorch 2.4): one
    vectorized pass a tensor instead of a dozen operations, 3–5× less time in the step (3% of an LTD
    training step); the values equal the loop's to float rounding. Only the parameters that require gradients
    are stepped (DLow's second stage freezes its VAE)."""
    params = [p for p in model.parameters() if p.requires_grad]
    try:
        return torch.optim.Adam(params, lr=lr, weight_decay=weight_decay, fused=True)
    except (RuntimeError, TypeError, ValueError):  # no fused Adam for this device or PyTorch
        return torch.optim.Adam(params, lr=lr, weight_decay=weight_decay)


class Trainer:
    """Train ``model`` on ``batches`` under ``config``, writing checkpoints and logs into ``run_dir``.

    ``validate_fn(model) -> float`` (lower is better) scores the model in eval mode; it runs on
    rank 0 only and its score is broadcast. ``payload`` is stored in every checkpoint beside the
    weights (the experiment config and what a Forecaster needs to rebuild the model).

    An *epoch* (the unit of ``decay="epoch"`` and of the model's ``on_epoch_end``, QuaterNet's
    per-epoch decays) is ``config.steps_per_epoch`` steps if set, else ``steps_per_epoch``, else
    the batch source's own ``steps_per_epoch()`` (``TrainBatches``: one window from every training
    sequence, Pavllo et al.'s epoch), else one step.
    """

    def __init__(
        self,
        model: nn.Module,
        *,
        batches: BatchSource,
        config: TrainConfig,
        run_dir: str | Path,
        loss_fn: Callable[[torch.Tensor, torch.Tensor], torch.Tensor],
        validate_fn: Callable[[nn.Module], float] | None = None,
        steps_per_epoch: int | None = None,
        payload: dict | None = None,
        dist: DistInfo = DistInfo(),
        device: torch.device | str = "cpu",
        progress: bool = True,
        header: dict | None = None,
    ):
        self.model, self.batches, self.cfg = model, batches, config
        self.run, self.loss_fn, self.validate_fn = RunFolder(run_dir), loss_fn, validate_fn
        # A batch source that knows its pass length gives the epoch; a default of one step would make
        # QuaterNet's per-epoch decays per-step ones (lr ×0.96 a step) without any warning.
        own = getattr(batches, "steps_per_epoch", None)
        self.steps_per_epoch = max(1, int(config.steps_per_epoch or steps_per_epoch or (own() if own else 1)))
        self.payload, self.dist, self.device = dict(payload or {}), dist, torch.device(device)
        self.trainable = any(p.requires_grad for p in model.parameters())
        self.optimizer = _adam(model, lr=config.lr, weight_decay=config.weight_decay) if self.trainable else None
        self.ema = (
            WeightAverage(model, decay=config.ema, start=config.ema_start)
            if config.ema > 0 and self.trainable
            else None
        )
        self.net = self._wrap(model)
        self.stopper = EarlyStopping(patience=config.patience, min_improvement=config.min_improvement)
        self.step, self.finished, self.last_score, self.last_validated = 0, False, math.nan, -1
        self.resumed_finished = False  # resumed a run that had already finished: nothing new to log
        self.header = header  # logged when training starts (a distributed run: its processes and backend)
        metric = getattr(validate_fn, "metric", "validation score")  # what the score measures, for progress lines
        self.log = RunLogger(
            self.run.path, enabled=dist.is_main, progress=progress, total=config.max_steps, metric=metric
        )

    # --- public --------------------------------------------------------------------------
    @property
    def epoch(self) -> int:
        return self.step // self.steps_per_epoch

    def fit(self) -> FitResult:
        """Train until ``max_steps`` or early stopping, then load the best validated weights."""
        self.log.open(self.step)
        try:
            if self.header:
                self.log.event({"step": self.step, **self.header})
            if not self.finished:
                self._loop()
                if not self.stopper.should_stop and self.last_validated != self.step:
                    self._validate()  # the end of a run is always validated
                self.finished = True
                self._save_last()
            self._restore_best()
        finally:
            self.log.close()
            getattr(self.batches, "close", lambda: None)()  # stops a prefetch thread
        return FitResult(self.step, self.stopper.best, self.stopper.best_step, self.stopper.should_stop)

    def _loop(self) -> None:
        while self.trainable and self.step < self.cfg.max_steps:
            self._train_step()
            if self.cfg.validate_every and self.step % self.cfg.validate_every == 0:
                self._validate()
                if self.stopper.should_stop:
                    return
            if self.cfg.checkpoint_every and self.step % self.cfg.checkpoint_every == 0:
                self._save_last()

    def resume(self, path: str | Path | None = None) -> int:
        """Continue from ``last.pt`` (or ``path``): weights, optimiser, step, RNG and sampler states."""
        path = Path(path or self.run.last)
        ckpt = load_torch_file(path, format=CHECKPOINT_FORMAT)
        try:  # a damaged or foreign checkpoint: missing entries, weights of other shapes
            state = ckpt["train"]
            self.model.load_state_dict(ckpt["model"])
            if self.optimizer is not None:
                self.optimizer.load_state_dict(state["optimizer"])
            self.batches.load_state_dict(state["batches"])
            if self.ema is not None:  # "model" holds the average, "train" the trained weights
                self.model.load_state_dict(state["model"])
                self.ema.load_state_dict({"updates": state["ema_updates"], "weights": ckpt["model"]})
            self.stopper.load_state_dict(state["early_stopping"])
            self.step = int(state["step"])
            # a finished run goes on where max_steps was raised since (and it did not stop early)
            self.finished = bool(state["finished"]) and (self.stopper.should_stop or self.step >= self.cfg.max_steps)
            self.resumed_finished = self.finished
            self.last_score, self.last_validated = float(state["last_score"]), int(state["last_validated"])
            restore_rng_state(state["rng"][min(self.dist.rank, len(state["rng"]) - 1)])
        except (KeyError, TypeError, ValueError, RuntimeError, IndexError, AttributeError) as err:
            detail = " ".join(str(err).split())[:300]
            raise InputError(f"{path}: not a resumable training checkpoint ({type(err).__name__}: {detail})") from None
        check_finite_weights(self.model, source=str(path))
        self.log.truncate_after(self.step)
        return self.step

    # --- one step ------------------------------------------------------------------------
    def _train_step(self) -> None:
        seed, target = (x.to(self.device) for x in self.batches.next_batch())
        lr = self._lr()
        for group in self.optimizer.param_groups:
            group["lr"] = lr
        self.net.train()
        out = self.net(seed, target)
        loss = self.loss_fn(out.pred, out.target) + out.extra_loss
        self.optimizer.zero_grad(set_to_none=True)
        loss.backward()
        # the norm is of the all-reduced gradient, so every rank takes the same decision below
        max_norm = self.cfg.clip if self.cfg.clip > 0 else math.inf
        norm = float(torch.nn.utils.clip_grad_norm_(self.model.parameters(), max_norm))
        value = self._mean_over_ranks(loss.detach())
        if not (math.isfinite(value) and math.isfinite(norm)):
            self._diverged(value, norm)
        self.optimizer.step()
        if self.ema is not None:
            self.ema.update(self.model)
        self.step += 1
        if self.step % self.steps_per_epoch == 0:
            getattr(self.model, "on_epoch_end", lambda: None)()
        terms = getattr(self.model, "loss_terms", None)  # this rank's terms of the step, for the log
        self.log.step(
            self.step, loss=value, lr=lr, grad_norm=norm, epoch=self.epoch, every=self.cfg.log_every, terms=terms
        )

    def _lr(self) -> float:
        c = self.cfg
        return learning_rate(
            self.step,
            self.epoch,
            base=c.lr,
            mode=c.decay,
            rate=c.decay_rate,
            every=c.decay_every,
            milestones=c.lr_milestones,
            values=c.lr_values,
            constant_epochs=c.lr_constant_epochs,
            epochs=c.lr_epochs,
        )

    def _mean_over_ranks(self, loss: torch.Tensor) -> float:
        if self.dist.enabled:
            loss = loss.clone()
            torch.distributed.all_reduce(loss)
            loss /= self.dist.world_size
        return float(loss)

    def _diverged(self, loss: float, norm: float) -> None:
        message = f"training diverged at step {self.step + 1}: loss {loss}, gradient norm {norm}; {self._kept()}"
        self.log.event({"step": self.step + 1, "diverged": True, "loss": loss, "grad_norm": norm})
        raise TrainingDiverged(message)

    # --- validation and checkpoints --------------------------------------------------------
    def _validate(self) -> None:
        if self.validate_fn is None:
            return
        score = math.nan
        if self.dist.is_main:
            with self._model_weights():
                self.model.eval()
                with torch.no_grad():
                    score = float(self.validate_fn(self.model))
        score = broadcast_float(score, self.dist, device=self.device)
        if not math.isfinite(score):
            self._invalid_score(score)
        self.last_score, self.last_validated = score, self.step
        improved = self.stopper.update(score, step=self.step)
        self.log.validation(self.step, score=score, best=self.stopper.best, bad_rounds=self.stopper.bad_rounds)
        if improved and self.cfg.restore_best:
            self._save(self.run.best, with_train_state=False)

    def _model_weights(self):
        """The model as the run gives it (validated, saved, tested) inside the block: the weights' average
        where ``train.ema`` is on, else the trained weights themselves."""
        return self.ema.applied(self.model) if self.ema is not None else contextlib.nullcontext(self.model)

    def _kept(self) -> str:
        last = self.run.last
        return f"the last good checkpoint {last} is kept" if last.is_file() else "no checkpoint was written yet"

    def _invalid_score(self, score: float) -> None:
        self.log.event({"step": self.step, "validation": str(score), "diverged": True})
        raise TrainingDiverged(
            f"validation score {score} at step {self.step}: the model's predictions are not finite numbers; "
            f"{self._kept()}"
        )

    def _save_last(self) -> None:
        self._save(self.run.last, with_train_state=True)

    def _save(self, path: Path, *, with_train_state: bool) -> None:
        rng = self._gather_rng() if with_train_state else None
        if not self.dist.is_main:
            return
        ckpt = {
            "format": CHECKPOINT_FORMAT,
            **self.payload,
            "model": self.model.state_dict() if self.ema is None else self.ema.weights(),
            "step": self.step,
            "score": self.last_score,
        }
        if with_train_state:
            ckpt["train"] = {
                "step": self.step,
                "finished": self.finished,
                "last_score": self.last_score,
                "last_validated": self.last_validated,
                "optimizer": self.optimizer.state_dict() if self.optimizer is not None else {},
                "batches": self.batches.state_dict(),
                "early_stopping": self.stopper.state_dict(),
                "rng": rng,
            }
            if self.ema is not None:  # the trained weights beside their average ("model")
                ckpt["train"].update(model=self.model.state_dict(), ema_updates=self.ema.updates)
        save_torch_file(path, ckpt)

    def _gather_rng(self) -> list[dict]:
        """Every rank's random state (dropout masks differ per rank), collected on rank 0."""
        state = capture_rng_state()
        if not self.dist.enabled:
            return [state]
        states = [None] * self.dist.world_size
        torch.distributed.all_gather_object(states, state)
        return states

    def _restore_best(self) -> None:
        # Only rank 0 goes on to test the model, and only it can be sure to see the files it
        # wrote (the other ranks may run on other nodes).
        best = self.run.best
        if self.dist.is_main and self.validate_fn is not None and self.cfg.restore_best and best.is_file():
            self.model.load_state_dict(load_torch_file(best, format=CHECKPOINT_FORMAT)["model"])
            if self.resumed_finished:
                return  # this run logged its restored_best line when it finished
            self.log.event({"step": self.step, "restored_best": self.stopper.best_step, "best": self.stopper.best})
        elif self.ema is not None:  # the run's weights are the last average: the test scores those
            self.model.load_state_dict(self.ema.weights())

    def _wrap(self, model: nn.Module) -> nn.Module:
        if not (self.dist.enabled and self.trainable):
            return model
        from torch.nn.parallel import DistributedDataParallel  # here: a distributed run alone needs it

        ids = [self.device.index] if self.device.type == "cuda" else None
        return DistributedDataParallel(model, device_ids=ids)
