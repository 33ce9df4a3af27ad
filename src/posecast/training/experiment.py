"""Wire one experiment: store → normalizer → model → batches → trainer → best weights → test.

``train_experiment(cfg, run_dir=...)`` is what ``posecast train`` runs (also under ``torchrun``).
After training, the best weights are tested with the config's protocol (``posecast.evaluation``)
into ``RUN/eval/<protocol>.json``; ``test_fn`` replaces that test, ``evaluate=False`` skips it. A resume
says its step (with ``progress``); resuming a finished run keeps its test result instead of testing again.
A run without a protocol (``eval.protocol: none``: a positions model on the store's own splits) validates
with the built-in best-of-K ADE (:func:`~posecast.training.validation.make_sample_validator`) and is not
tested. A fresh run with ``train.init_from`` starts from that checkpoint's weights (``MotionModel.start_from``).

Seeding: a run draws its initial weights, dropout masks and other torch/NumPy/Python randomness from the global
generators, seeded from ``train.seed`` (a bit-exact resume restores them from the checkpoint).
``train_experiment`` gives the caller's generator states back when it returns or fails, so training leaves
the caller's random streams where they were; :func:`build_trainer` alone does not (it seeds them).
"""

from __future__ import annotations

import contextlib
import functools
import random
import shutil
from collections.abc import Callable
from pathlib import Path

import numpy as np
import torch

from posecast.data.normalization import Normalizer, fit_normalizer
from posecast.data.store import MotionStore
from posecast.errors import InputError
from posecast.evaluation.protocols import get_protocol
from posecast.evaluation.report import save_run_result
from posecast.evaluation.resolve import family_of
from posecast.evaluation.runner import evaluate_forecaster
from posecast.evaluation.samples import protocol_records
from posecast.fileio import (
    atomic_write_text,
    check_writable,
    clean_temp_files,
    exclusive_lock,
    load_torch_file,
)
from posecast.forecaster import Forecaster
from posecast.models import build_model, check_finite_weights, model_entry
from posecast.runs import RunFolder
from posecast.training.batches import TrainBatches
from posecast.training.checkpoint import capture_rng_state, restore_rng_state
from posecast.training.config import NO_PROTOCOL, ExperimentConfig
from posecast.training.distributed import DistInfo, setup_distributed, shard, teardown_distributed
from posecast.training.losses import LOSSES
from posecast.training.sampler import WindowSampler
from posecast.training.trainer import CHECKPOINT_FORMAT, FitResult, Trainer
from posecast.training.validation import make_sample_validator, make_validator

__all__ = ["train_experiment", "build_trainer", "seed_everything", "kept_rng_state", "TestFn"]

#: ``test_fn(forecaster, store, protocol) -> dict`` in the ``posecast score --json`` shape.
TestFn = Callable[[Forecaster, MotionStore, str], dict]


def seed_everything(seed: int) -> None:
    """Seed the global generators of Python, NumPy and torch (all devices): process-wide state, which
    :func:`train_experiment` saves before and restores after (:func:`kept_rng_state`)."""
    random.seed(seed)
    np.random.seed(seed % 2**32)
    torch.manual_seed(seed)


@contextlib.contextmanager
def kept_rng_state():
    """The global random states of Python, NumPy and torch (CPU and CUDA) as they were before the block, also
    after a failure: what a run seeds inside stays inside."""
    state = capture_rng_state()
    try:
        yield
    finally:
        restore_rng_state(state)


def train_experiment(
    cfg: ExperimentConfig,
    *,
    run_dir: str | Path,
    resume: bool = False,
    evaluate: bool = True,
    test_fn: TestFn | None = None,
    progress: bool = True,
) -> FitResult:
    """Train ``cfg`` into ``run_dir`` (``resume``: continue its last checkpoint), then test the best weights.

    The run seeds the global generators from ``cfg.train.seed``; the caller's states are restored after.
    """
    with kept_rng_state():
        return _train_experiment(
            cfg, run_dir=run_dir, resume=resume, evaluate=evaluate, test_fn=test_fn, progress=progress
        )


def _train_experiment(
    cfg: ExperimentConfig, *, run_dir, resume: bool, evaluate: bool, test_fn: TestFn | None, progress: bool
) -> FitResult:
    test_fn = (test_fn or evaluate_forecaster) if evaluate else None
    info, device = setup_distributed(cfg.train.device)
    created = not Path(run_dir).exists()
    fresh = False  # this process started the run: until its first last.pt, a failure removes what it wrote
    try:
        # rank 0 owns the run folder: one process at a time, the leftovers of killed ones removed
        with run_lock(run_dir) if info.is_main else contextlib.nullcontext():
            if info.is_main:
                _prepare_run_dir(Path(run_dir), resume=resume)
            fresh = info.is_main and not resume
            trainer, forecaster, store = build_trainer(
                cfg, run_dir=run_dir, dist=info, device=device, resume=resume, progress=progress, write_config=False
            )
            if resume:
                trainer.resume()  # a damaged checkpoint or log is found before config.yaml is rewritten
                if info.is_main and progress:
                    _say_resume(trainer, run_dir)
            if info.is_main:
                _write_config(cfg, Path(run_dir), dist=info)
            fit = trainer.fit()
            if test_fn is not None and info.is_main:
                _test(trainer, forecaster, store, cfg, test_fn=test_fn, run_dir=Path(run_dir))
            return fit
    except BaseException as err:
        if fresh and isinstance(err, Exception) and not RunFolder(run_dir).last.is_file():
            _remove_unresumable_run(Path(run_dir))  # nothing to resume: no config, log or best.pt of it stays
        if created and info.is_main:
            _remove_empty_folders(Path(run_dir))  # a run that failed before writing anything leaves nothing
        raise
    finally:
        teardown_distributed()


def _say_resume(trainer: Trainer, run_dir) -> None:
    """``--resume`` says where it goes on (stdout, with the result: stderr's lines are the progress and errors)."""
    if trainer.resumed_finished:
        line = f"train: {run_dir} finished at step {trainer.step}; nothing to train"
    else:
        line = f"train: resuming {run_dir} at step {trainer.step} of {trainer.cfg.max_steps}"
    print(line, flush=True)


def _test(trainer: Trainer, forecaster, store, cfg: ExperimentConfig, *, test_fn: TestFn, run_dir: Path) -> None:
    """Test the best weights into ``RUN/eval/<protocol>.json``; a resumed run that had finished already keeps
    the result it has (``posecast train`` prints it)."""
    if not cfg.eval.has_protocol:
        return  # nothing to test on (posecast train says so)
    if trainer.resumed_finished and RunFolder(run_dir).eval(cfg.eval.protocol).is_file():
        return
    save_run_result(run_dir, test_fn(forecaster, store, cfg.eval.protocol), preset=cfg.name, seed=cfg.train.seed)


def _remove_unresumable_run(run_dir: Path) -> None:
    """What a fresh run that failed before its first ``last.pt`` wrote (a full disk): a best.pt alone would
    block the folder (nothing to resume), a config and log alone describe no run."""
    run = RunFolder(run_dir)
    for path in (run.config, run.log, run.best):
        with contextlib.suppress(OSError):
            path.unlink(missing_ok=True)
    for folder in run.folders:
        clean_temp_files(folder)
    with contextlib.suppress(OSError):
        shutil.rmtree(run.tensorboard)


def _remove_empty_folders(run_dir: Path) -> None:
    for folder in RunFolder(run_dir).folders:
        with contextlib.suppress(OSError):  # not empty (or not there): keep it
            folder.rmdir()


def run_lock(run_dir: str | Path):
    """An exclusive lock on a run folder (``RunFolder.lock``) for as long as a process trains into it."""
    run = RunFolder(run_dir)
    check_writable(run.path, folder=True, what="run folder")
    return exclusive_lock(run.lock, what=f"run folder {run.path}")


def _prepare_run_dir(run_dir: Path, *, resume: bool) -> None:
    """Under the run lock: remove temporary files of killed runs; a fresh run starts fresh files."""
    run = RunFolder(run_dir)
    for folder in run.folders:
        check_writable(folder, folder=True, what="run folder")  # before the work, not at the first checkpoint
        clean_temp_files(folder)
    for path in (run.config, run.log):
        check_writable(path, what="run file")
    last = run.last
    if resume and not last.is_file():
        raise InputError(f"{last}: nothing to resume (no checkpoint in {run_dir})")
    if not resume:
        if last.is_file():  # another process may have finished a run here since the CLI looked
            raise InputError(
                f"{run_dir}: holds a run already; continue it with --resume {run_dir} or choose another --out"
            )
        if run.best.is_file():  # weights of their own (an imported model, a run killed before its first last one)
            raise InputError(
                f"{run_dir}: holds {run.best} but no {last.name} to resume; choose another --out (or remove it)"
            )
        # What a run killed before its first checkpoint left: its log is no part of this run.
        run.log.unlink(missing_ok=True)


def build_trainer(
    cfg: ExperimentConfig,
    *,
    run_dir: str | Path,
    dist: DistInfo = DistInfo(),
    device: torch.device | str = "cpu",
    resume: bool = False,
    progress: bool = True,
    write_config: bool = True,
) -> tuple[Trainer, Forecaster, MotionStore]:
    """Everything a run needs, built deterministically from ``cfg`` (the trainer not yet resumed);
    ``write_config``: write ``config.yaml`` (``train_experiment`` writes it after the resume's checks).
    Seeds the global generators (:func:`seed_everything`) and leaves them seeded."""
    run_dir, device = Path(run_dir), torch.device(device)
    if not cfg.data.store:
        raise InputError("no data store: set data.store (the CLI's --data) to a folder made by `posecast prepare`")
    _check_config(cfg)
    store = MotionStore.open(cfg.data.store)
    _check_store(cfg, store)
    skeleton = store.skeleton_object()  # a preset, or the skeleton a BVH store records
    seed_everything(cfg.train.seed)
    normalizer = _normalizer(cfg, store, run_dir=run_dir, resume=resume)
    model = build_model(cfg.model, skeleton=skeleton, rep=cfg.data.representation).to(device)
    if not resume:  # a resumed run's checkpoint holds every weight already
        init, source = _init_weights(cfg.train.init_from, map_location=device)
        model.start_from(init, source=source)
        if init is not None:
            check_finite_weights(model, source=source)
    if model.is_trainable and cfg.train.max_steps < 1:
        raise InputError(
            f"train.max_steps={cfg.train.max_steps}: model {cfg.model.backbone!r} has weights to train; "
            "give at least 1 step"
        )
    meta = {"dataset": store.dataset, "fps": store.fps, "preset": cfg.name, "seed": cfg.train.seed}
    forecaster = Forecaster(
        model, model_config=cfg.model, skeleton=skeleton, rep=cfg.data.representation, normalizer=normalizer, meta=meta
    )
    batches = _batches(cfg, store, skeleton=skeleton, normalizer=normalizer, dist=dist)
    validate_fn = _validate_fn(cfg, store, forecaster) if dist.is_main else (lambda model: float("nan"))
    loss_name = model.default_loss if cfg.train.loss == "auto" else cfg.train.loss
    loss_fn = functools.partial(LOSSES[loss_name], joint_size=model.joint_size)
    payload = {"config": cfg.to_dict(), "forecaster": forecaster.payload()}
    if dist.is_main and write_config:
        _write_config(cfg, run_dir, dist=dist)
    trainer = Trainer(
        model,
        batches=batches,
        config=cfg.train,
        run_dir=run_dir,
        loss_fn=loss_fn,
        validate_fn=validate_fn,
        payload=payload,
        dist=dist,
        device=device,
        progress=progress,
        header={"distributed": dist.describe(cfg.data.batch_size)} if dist.enabled else None,
    )
    return trainer, forecaster, store


def _init_weights(init_from: str, *, map_location) -> tuple[dict | None, str]:
    """The model weights ``train.init_from`` names (a checkpoint, or a run folder: its best, else last one),
    or None where it names none, and the file they come from. A missing or foreign file is one line naming it."""
    if not init_from:
        return None, "train.init_from"
    path = Path(init_from)
    if path.is_dir():
        try:
            path = RunFolder(path).best_or_last()
        except InputError as err:
            raise InputError(f"train.init_from={init_from}: {err}") from None
    elif not path.is_file():
        raise InputError(f"train.init_from={init_from}: no such checkpoint or run folder")
    ckpt = load_torch_file(path, what="checkpoint", format=CHECKPOINT_FORMAT, map_location=map_location)
    if not isinstance(ckpt.get("model"), dict):
        raise InputError(f"{path}: not a posecast checkpoint (no 'model' weights); train.init_from names it")
    return ckpt["model"], str(path)


def _check_config(cfg: ExperimentConfig) -> None:
    """Fail before the run writes anything when the config cannot work (the model's and the protocol's needs)."""
    model_entry(cfg.model.backbone).cls.check_config(cfg.model.options, seed_frames=cfg.data.seed_frames)
    if not cfg.eval.has_protocol:
        if cfg.data.representation != "xyz":
            raise InputError(
                f"eval.protocol={NO_PROTOCOL}: only a positions model (data.representation=xyz) validates without a "
                f"protocol; name one (posecast list protocols)"
            )
        return
    protocol = get_protocol(cfg.eval.protocol)
    if cfg.data.representation == "xyz" and family_of(protocol).representation != "xyz":
        raise InputError(
            f"data.representation=xyz: a positions model cannot be scored with the rotation protocol "
            f"{protocol.name} (eval.protocol); choose a positions protocol or a rotation representation"
        )


def _check_store(cfg: ExperimentConfig, store: MotionStore) -> None:
    """Fail before training, not after it, when the store does not fit the config."""
    if store.holds_positions and cfg.data.representation != "xyz":  # data.features.pose_features: xyz only
        raise InputError(
            f"{store.path}: holds joint positions in metres (a `posecast prepare {store.dataset}` store), which train "
            f"data.representation=xyz only, not {cfg.data.representation}"
        )
    if store.dataset != cfg.data.dataset:
        raise InputError(
            f"{store.path}: a {store.dataset!r} store, but {cfg.name or 'the config'} is for "
            f"{cfg.data.dataset!r} (override data.dataset={store.dataset} if that is intended)"
        )
    if not cfg.eval.has_protocol:
        return
    protocol = get_protocol(cfg.eval.protocol)
    if not protocol.accepts_skeleton(store.skeleton):
        raise InputError(
            f"{store.path}: skeleton {store.skeleton!r}, but protocol {protocol.name} scores {protocol.skeleton!r}"
        )


def _normalizer(cfg: ExperimentConfig, store: MotionStore, *, run_dir: Path, resume: bool) -> Normalizer:
    """Fitted on the training frames, or read back from the run being resumed (the same numbers)."""
    last = RunFolder(run_dir).last
    if resume and last.is_file():
        ckpt = load_torch_file(last, format=CHECKPOINT_FORMAT)
        try:
            return Normalizer.from_state_dict(ckpt["forecaster"]["normalizer"])
        except (KeyError, TypeError, ValueError) as err:
            raise InputError(f"{last}: damaged checkpoint (no usable normalizer: {type(err).__name__} {err})") from None
    records = _training_records(cfg, store)
    return fit_normalizer(store, rep=cfg.data.representation, mode=cfg.data.normalization, records=records)


def _training_records(cfg: ExperimentConfig, store: MotionStore) -> list:
    """The training sequences: the protocol's (H3.6M 3D: subjects 1, 6, 7, 8, 9), else the store's train split."""
    if not cfg.eval.has_protocol:
        records = store.sequences("train")
        if not records:
            raise InputError(f"{store.path}: the store has no training sequences")
        return records
    records = protocol_records(store, cfg.eval.protocol, "train")
    if not records:
        subjects = get_protocol(cfg.eval.protocol).split_subjects("train")
        raise InputError(
            f"{store.path}: the store has no training sequences"
            + (f" of subjects {list(subjects)}" if subjects else "")
        )
    return records


def _batches(cfg: ExperimentConfig, store: MotionStore, *, skeleton, normalizer, dist: DistInfo):
    d = cfg.data
    # The protocol picks the training sequences: H3.6M 3D trains on subjects 1, 6, 7, 8, 9
    # (docs/protocols/mpjpe.md#splits).
    records = _training_records(cfg, store)
    window = d.seed_frames + d.target_frames
    try:
        sampler = WindowSampler(
            [r.length for r in records],
            window=window,
            batch_size=d.batch_size,
            seed=cfg.train.seed,
            mode=d.windows,
            time_reversal=d.time_reversal,
            groups=[str(r.subject) for r in records],  # "independent": a uniform subject first
        )
        rows = shard(d.batch_size, dist)
    except ValueError as err:
        raise InputError(f"{store.path}: {err}") from None
    batches = TrainBatches(
        store,
        record_ids=[r.id for r in records],
        sampler=sampler,
        skeleton=skeleton,
        rep=d.representation,
        normalizer=normalizer,
        seed_frames=d.seed_frames,
        target_frames=d.target_frames,
        rows=rows,
        prefetch=cfg.train.num_workers,
    )
    return batches


def _validate_fn(cfg: ExperimentConfig, store: MotionStore, forecaster: Forecaster):
    """The validation of the run: the protocol's (its family's predictions, scores and criterion; a stochastic
    family's too), or without a protocol the built-in best-of-K ADE on the store's validation split."""
    if not cfg.eval.has_protocol:
        validator = make_sample_validator(
            store,
            records=store.sequences("validation"),
            seed_frames=cfg.data.seed_frames,
            target_frames=cfg.eval.validation_frames or cfg.data.target_frames,
            samples=cfg.eval.samples,
            windows=cfg.eval.validation_windows,
        )
    else:
        try:
            validator = make_validator(store, protocol=cfg.eval.protocol, frames=cfg.eval.validation_frames or None)
        except InputError as err:  # name the config key, not the CLI option the message may speak of
            raise InputError(f"eval.validation_frames={cfg.eval.validation_frames}: {err}") from None

    def validate(model) -> float:
        return validator(forecaster)

    validate.metric = validator.metric  # what the progress lines call the score
    return validate


def _write_config(cfg: ExperimentConfig, run_dir: Path, *, dist: DistInfo = DistInfo()) -> None:
    """``config.yaml``; a distributed run's starts with a comment of how it ran (YAML readers skip it: the
    file stays a config that ``posecast train`` takes)."""
    note = ""
    if dist.enabled:
        per = cfg.data.batch_size // dist.world_size
        note = (
            f"# trained by {dist.world_size} processes (torchrun, backend {dist.backend}): data.batch_size "
            f"{cfg.data.batch_size} is the global batch, {per} windows a process\n"
        )
    atomic_write_text(RunFolder(run_dir).config, note + cfg.to_yaml())
