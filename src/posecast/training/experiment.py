"""Wire one experiment: store → normalizer → model → batches → trainer → best weights → test.

``train_experiment(cfg, run_dir=...)`` is what ``posecast train`` runs (also under ``torchrun``).
After training, the best weights are tested with the config's protocol (``posecast.evaluation``)
into ``RUN/eval/<protocol>.json``; ``test_fn`` replaces that test, ``evaluate=False`` skips it.
"""

from __future__ import annotations

import functools
import random
from collections.abc import Callable
from pathlib import Path

import numpy as np
import torch

from posecast.data.normalization import Normalizer, fit_normalizer
from posecast.data.store import MotionStore
from posecast.errors import InputError
from posecast.evaluation.protocols import get_protocol
from posecast.evaluation.runner import evaluate_samples
from posecast.evaluation.samples import protocol_samples
from posecast.fileio import write_json
from posecast.forecaster import Forecaster
from posecast.models import build_model
from posecast.training.batches import TrainBatches
from posecast.training.checkpoint import load_checkpoint
from posecast.training.config import ExperimentConfig
from posecast.training.distributed import DistInfo, setup_distributed, shard, teardown_distributed
from posecast.training.losses import LOSSES
from posecast.training.sampler import WindowSampler
from posecast.training.trainer import FitResult, Trainer
from posecast.training.validation import make_validator

__all__ = ["train_experiment", "build_trainer", "evaluate_forecaster", "seed_everything", "TestFn"]

#: ``test_fn(forecaster, store, protocol) -> dict`` in the ``posecast score --json`` shape.
TestFn = Callable[[Forecaster, MotionStore, str], dict]


def seed_everything(seed: int) -> None:
    """Seed Python, NumPy and torch (all devices)."""
    random.seed(seed)
    np.random.seed(seed % 2**32)
    torch.manual_seed(seed)


def evaluate_forecaster(forecaster: Forecaster, data, protocol: str, *, target_frames: int | None = None) -> dict:
    """Score ``forecaster`` on the windows of ``protocol`` from ``data`` (a store, its folder, a raw H3.6M folder)."""
    samples = protocol_samples(data, protocol, target_frames=target_frames)
    if not samples.scoring_skeleton().same_joints(forecaster.skeleton):
        raise InputError(f"{getattr(data, 'path', data)}: the data's skeleton {samples.scoring_skeleton().name!r} has other joints "
                         f"than the model's {forecaster.skeleton.name!r}")  # fmt: skip
    return evaluate_samples(forecaster.predict, samples)


def train_experiment(cfg: ExperimentConfig, *, run_dir: str | Path, resume: bool = False, evaluate: bool = True,
                     test_fn: TestFn | None = None, progress: bool = True) -> FitResult:  # fmt: skip
    """Train ``cfg`` into ``run_dir`` (``resume``: continue its ``last.pt``), then test the best weights."""
    test_fn = (test_fn or evaluate_forecaster) if evaluate else None
    info, device = setup_distributed(cfg.train.device)
    try:
        trainer, forecaster, store = build_trainer(cfg, run_dir=run_dir, dist=info, device=device, resume=resume,
                                                   progress=progress)  # fmt: skip
        if resume:
            trainer.resume()
        result = trainer.fit()
        if test_fn is not None and info.is_main:
            _write_eval(test_fn(forecaster, store, cfg.eval.protocol), cfg, run_dir=Path(run_dir))
        return result
    finally:
        teardown_distributed()


def build_trainer(cfg: ExperimentConfig, *, run_dir: str | Path, dist: DistInfo = DistInfo(),
                  device: torch.device | str = "cpu", resume: bool = False,
                  progress: bool = True) -> tuple[Trainer, Forecaster, MotionStore]:  # fmt: skip
    """Everything a run needs, built deterministically from ``cfg`` (the trainer not yet resumed)."""
    run_dir, device = Path(run_dir), torch.device(device)
    if not cfg.data.store:
        raise InputError("no data store: set data.store (the CLI's --data) to a folder made by `posecast prepare`")
    store = MotionStore.open(cfg.data.store)
    _check_store(cfg, store)
    skeleton = store.skeleton_object()  # a preset, or the skeleton a BVH store records
    seed_everything(cfg.train.seed)
    normalizer = _normalizer(cfg, store, run_dir=run_dir, resume=resume)
    model = build_model(cfg.model, skeleton=skeleton, rep=cfg.data.representation).to(device)
    meta = {"dataset": store.dataset, "fps": store.fps, "preset": cfg.name, "seed": cfg.train.seed}
    forecaster = Forecaster(model, model_config=cfg.model, skeleton=skeleton, rep=cfg.data.representation,
                            normalizer=normalizer, meta=meta)  # fmt: skip
    batches = _batches(cfg, store, skeleton=skeleton, normalizer=normalizer, dist=dist)
    validate_fn = _validate_fn(cfg, store, forecaster) if dist.is_main else (lambda model: float("nan"))
    loss_name = model.default_loss if cfg.train.loss == "auto" else cfg.train.loss
    loss_fn = functools.partial(LOSSES[loss_name], joint_size=model.joint_size)
    payload = {"config": cfg.to_dict(), "forecaster": forecaster.payload()}
    if dist.is_main:
        _write_config(cfg, run_dir)
    trainer = Trainer(model, batches=batches, config=cfg.train, run_dir=run_dir, loss_fn=loss_fn,
                      validate_fn=validate_fn, payload=payload, dist=dist,
                      device=device, progress=progress)  # fmt: skip
    return trainer, forecaster, store


def _check_store(cfg: ExperimentConfig, store: MotionStore) -> None:
    """Fail before training, not after it, when the store does not fit the config."""
    if store.dataset != cfg.data.dataset:
        raise InputError(f"{store.path}: a {store.dataset!r} store, but {cfg.name or 'the config'} is for "
                         f"{cfg.data.dataset!r} (override data.dataset={store.dataset} if that is intended)")  # fmt: skip
    protocol = get_protocol(cfg.eval.protocol)
    if not protocol.accepts_skeleton(store.skeleton):
        raise InputError(f"{store.path}: skeleton {store.skeleton!r}, but protocol {protocol.name} scores {protocol.skeleton!r}")


def _normalizer(cfg: ExperimentConfig, store: MotionStore, *, run_dir: Path, resume: bool) -> Normalizer:
    """Fitted on the training frames, or read back from the run being resumed (the same numbers)."""
    last = run_dir / "checkpoints" / "last.pt"
    if resume and last.is_file():
        return Normalizer.from_state_dict(load_checkpoint(last)["forecaster"]["normalizer"])
    return fit_normalizer(store, rep=cfg.data.representation, mode=cfg.data.normalization)


def _batches(cfg: ExperimentConfig, store: MotionStore, *, skeleton, normalizer, dist: DistInfo):
    d = cfg.data
    records = store.sequences("train")
    if not records:
        raise InputError(f"{store.path}: the store has no training sequences")
    window = d.seed_frames + d.target_frames
    try:
        sampler = WindowSampler([r.length for r in records], window=window, batch_size=d.batch_size,
                                seed=cfg.train.seed, mode=d.windows)  # fmt: skip
        rows = shard(d.batch_size, dist)
    except ValueError as err:
        raise InputError(f"{store.path}: {err}") from None
    batches = TrainBatches(store, record_ids=[r.id for r in records], sampler=sampler, skeleton=skeleton,
                           rep=d.representation, normalizer=normalizer, seed_frames=d.seed_frames,
                           target_frames=d.target_frames, rows=rows, prefetch=cfg.train.num_workers)  # fmt: skip
    return batches


def _validate_fn(cfg: ExperimentConfig, store: MotionStore, forecaster: Forecaster):
    frames = cfg.eval.validation_frames or cfg.data.target_frames
    validator = make_validator(store, protocol=cfg.eval.protocol, seed_frames=cfg.data.seed_frames, frames=frames)
    return lambda model: validator(forecaster.predict)


def _write_config(cfg: ExperimentConfig, run_dir: Path) -> None:
    run_dir.mkdir(parents=True, exist_ok=True)
    (run_dir / "config.yaml").write_text(cfg.to_yaml())


def _write_eval(result: dict, cfg: ExperimentConfig, *, run_dir: Path) -> Path:
    path = run_dir / "eval" / f"{cfg.eval.protocol}.json"
    write_json(path, {**result, "run": str(run_dir), "preset": cfg.name, "seed": cfg.train.seed})
    return path
