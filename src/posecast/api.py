"""The Python API: the same functions the command line runs, and the front door ``posecast.<name>`` exports.

Nothing here imports torch until a function needs it: the listings (``list_models``, ``list_protocols``,
``list_datasets``, ``list_presets``) never do.
"""

from __future__ import annotations

import contextlib
import os
from pathlib import Path
from typing import TYPE_CHECKING

from posecast.errors import InputError, unknown_name
from posecast.fileio import check_writable, clean_temp_files, exclusive_lock, load_npz
from posecast.lazy import lazy_exports
from posecast.runs import RunFolder

if TYPE_CHECKING:  # each function imports what it needs: `posecast score` loads no config, model or training code
    from posecast.evaluation.window_export import ProtocolWindows
    from posecast.forecaster import Forecaster

_REEXPORTED, __getattr__, __dir__ = lazy_exports(
    __name__,
    {
        "posecast.data.datasets": ("get_dataset",),
        "posecast.evaluation.clips": ("export_clip", "load_clip", "render_clip"),
    },
)

__all__ = [
    "list_models",
    "list_protocols",
    "list_datasets",
    "list_presets",
    "create_model",
    "load",
    "score",
    "prepare",
    "score_file",
    "windows",
    "baseline",
    "train",
    "evaluate",
    "import_model",
    *_REEXPORTED,
]


def list_models() -> list[str]:
    """The registered model names, sorted: backbones and the parameter-free baselines (``zero_velocity``,
    ``constant_velocity``); read from the model files without importing torch, and with any model registered
    in this process (``posecast.models.register_model``)."""
    from posecast.models.manifest import known_models

    return sorted(known_models())


def list_protocols() -> list[str]:
    """The registered evaluation protocols (``amass-spl``, ``h36m-srnn``, ``h36m-3d-256``, …), in registration
    order: what ``protocol=`` of :func:`evaluate`, :func:`score` and :func:`baseline` takes."""
    from posecast.evaluation.protocols import list_protocols as registered

    return registered()


def list_datasets() -> list[str]:
    """The registered datasets (``amass``, ``h36m``, ``cmu``, ``3dpw``, ``bvh``, …), sorted: what :func:`prepare`
    converts from their raw folders (``posecast list datasets`` says what each reads); ``synthetic`` is generated,
    not prepared (``data="synthetic"`` of :func:`evaluate`)."""
    from posecast.data.datasets import list_datasets as registered

    return registered()


def list_presets() -> list[str]:
    """The experiment presets, ``<dataset>/<row>`` (``amass/rnn-spl``), sorted: what :func:`train` takes
    (a YAML file works too)."""
    from posecast.config import list_presets as shipped

    return shipped()


def create_model(
    name: str,
    *,
    skeleton: str = "smpl",
    rep: str = "rotmat",
    head: str | None = None,
    seed: int | None = None,
    **options,
):
    """An untrained :class:`~posecast.models.base.MotionModel` (a ``torch.nn.Module``) of the registered model
    ``name`` (:func:`list_models`) for the modelled joints of ``skeleton`` (a preset name or a ``Skeleton``) in
    the representation ``rep`` (``rotmat``, ``quat``, ``expmap``, ``xyz``).

    ``head``: a registered output head (``posecast.models.list_heads()``; None: the config's default);
    ``options``: sections of the model config by name, e.g. ``rnn={"hidden": 64}, spl={"hidden": 32}`` (the
    ``model.<name>`` keys of a preset). ``seed``: initialise the weights from this seed without moving torch's
    global random state; None draws them from it, as any ``nn.Module`` does.
    """
    import torch

    from posecast.models import build_model, model_config

    cfg = model_config(backbone=name, **({} if head is None else {"head": head}), **options)
    if seed is None:
        return build_model(cfg, skeleton=skeleton, rep=rep)
    with torch.random.fork_rng(devices=[]):
        torch.manual_seed(seed)
        return build_model(cfg, skeleton=skeleton, rep=rep)


def load(run: str | Path, *, map_location="cpu") -> Forecaster:
    """The :class:`~posecast.forecaster.Forecaster` of a run folder (its best checkpoint, else its last) or of a
    checkpoint file: the network with its normalizer, skeleton and representation, ready to ``predict``."""
    from posecast.forecaster import Forecaster

    return Forecaster.load(run, map_location=map_location)


def score(
    pred,
    target,
    *,
    protocol: str,
    skeleton=None,
    rep: str | None = "rotmat",
    actions=None,
    seed=None,
    fingerprint: str | None = None,
    data=None,
    **more,
) -> dict:
    """Score predictions of any codebase: ``pred`` and ``target`` flat arrays (N, T, F) of rotations (``rep``:
    ``rotmat``, ``quat``, ``expmap``; None infers it) or, for the 3D protocols, joint positions in mm, with the
    protocol ``protocol`` (:func:`list_protocols`); ``actions`` (N,) names each window's action. Returns the
    ``posecast score --json`` dict. The other arguments are those of :func:`posecast.evaluation.scoring.score`
    (``seed`` rows, a ``fingerprint`` of ``posecast windows`` or ``data`` to check the targets against; for a
    stochastic protocol, ``pred`` (N, K, T, J, 3) in metres, the windows' ``subjects``, ``sequences``, ``starts``
    and FID's ``fid_classifier``, ``fid_state``, ``fid_draws``)."""
    from posecast.evaluation.scoring import score as score_arrays

    return score_arrays(
        pred,
        target,
        protocol=protocol,
        skeleton=skeleton,
        rep=rep,
        actions=actions,
        seed=seed,
        fingerprint=fingerprint,
        data=data,
        **more,
    )


def prepare(dataset: str, *, raw: str | Path, out: str | Path, progress: bool = True, **options):
    """Convert the raw folder ``raw`` of a registered ``dataset`` (:func:`list_datasets`) into the memory-mapped
    store ``out`` that :func:`train` and :func:`evaluate` read, atomically (a bad file leaves ``out`` as it
    was); ``posecast prepare``. ``options``: the dataset's own (``splits``, ``seed``, ``source_fps``,
    ``train_sets``, … as :func:`posecast.data.prepare.prepare` lists them). Returns what was converted."""
    from posecast.data.prepare import prepare as prepare_store

    return prepare_store(dataset, raw=raw, out=out, progress=progress, **options)


def score_file(
    path: str | Path, *, protocol: str, skeleton: str | None = None, rep: str = "rotmat", data=None, **options
) -> dict:
    """Score an ``.npz`` with ``pred``, ``target`` (N, T, J·D), optional ``actions`` (N,), ``seed`` (N, Ts, J·D)
    and ``fingerprint`` (carried on from ``posecast windows``); ``data``: a store whose protocol windows the
    targets must be (:func:`~posecast.evaluation.window_export.check_windows`). A stochastic protocol's file holds
    ``pred`` (N, K, T, J, 3) in metres and, from ``posecast windows``, ``target``, ``seed``, ``subjects``,
    ``sequences``, ``starts`` (or ``data``); ``options``: FID's (``fid_classifier``, ``fid_state``, ``fid_draws``)."""
    from posecast.evaluation.scoring import score

    arrays = load_npz(path)
    missing = [key for key in ("pred", "target") if key not in arrays]
    if missing:
        raise InputError(f"{path}: missing array(s) {', '.join(missing)} (found: {', '.join(arrays) or 'none'})")
    for key in ("pred", "target"):
        if arrays[key].dtype.kind != "f":
            raise InputError(f"{path}: {key!r} holds {arrays[key].dtype} values, expected floating-point numbers")
    names = (
        ("actions", "action names"),
        ("fingerprint", "the fingerprint `posecast windows` wrote"),
        ("subjects", "subject names"),
        ("sequences", "sequence names"),
    )
    for key, what in names:
        if key in arrays and arrays[key].dtype.kind not in "US":
            raise InputError(f"{path}: {key!r} holds {arrays[key].dtype} values, expected {what} (strings)")
    if "starts" in arrays and arrays["starts"].dtype.kind not in "iu":
        raise InputError(f"{path}: 'starts' holds {arrays['starts'].dtype} values, expected first frames (integers)")
    sampled = {key: arrays[key] for key in ("subjects", "sequences", "starts") if key in arrays}
    if _sampled(protocol):
        options = {**sampled, **options}
    try:
        return score(
            arrays["pred"],
            arrays["target"],
            protocol=protocol,
            skeleton=skeleton,
            rep=rep,
            actions=arrays.get("actions"),
            seed=arrays.get("seed"),
            fingerprint=arrays.get("fingerprint"),
            data=data,
            **options,
        )
    except InputError as err:
        raise InputError(f"{path}: {err}") from None


def _sampled(protocol: str) -> bool:
    """Whether the protocol's family scores K futures a window (it takes the windows' names)."""
    from posecast.evaluation.resolve import family_of

    return family_of(protocol).sampled


def windows(protocol: str, *, data, out: str | Path, target_frames: int | None = None) -> ProtocolWindows:
    """Write the test windows ``protocol`` scores on ``data`` to ``out`` (.npz); ``posecast windows``."""
    from posecast.evaluation.window_export import protocol_windows, write_windows

    result = protocol_windows(data, protocol, target_frames=target_frames)
    write_windows(out, result)
    return result


def baseline(name: str, *, protocol: str, data, target_frames: int | None = None, **options) -> dict:
    """Score a parameter-free baseline (``posecast.models.list_baselines()``: zero-velocity,
    constant-velocity) on ``data`` (a store, a raw H3.6M or CMU folder, or ``"synthetic"``) with any protocol;
    ``options``: the protocol family's (a stochastic protocol's ``samples``, ``seed``, FID's: :func:`evaluate`)."""
    from posecast.evaluation.runner import baseline_forecaster, evaluate_samples
    from posecast.evaluation.samples import protocol_samples
    from posecast.models import baseline_model

    baseline_model(name)  # an unknown name fails before the data are read
    samples = protocol_samples(data, protocol, target_frames=target_frames)
    forecaster = baseline_forecaster(name, skeleton=samples.scoring_skeleton(), protocol=protocol)
    return evaluate_samples(forecaster, samples, **options)


def train(
    preset: str | Path | None = None,
    overrides: tuple[str, ...] | list[str] = (),
    *,
    data: str | Path | None = None,
    out: str | Path,
    resume: bool = False,
    evaluate: bool = True,
    progress: bool = True,
):
    """Train a preset (or YAML file) with dotted overrides on a prepared store into ``out``; ``posecast train``.

    ``resume``: continue the run in ``out`` from its last checkpoint, with the config it was trained
    with (``preset``, if given, must be that one) and ``overrides`` of the keys a resume may change
    (``posecast.training.resume.MAY_CHANGE_ON_RESUME``, e.g. ``train.max_steps=…``).
    Returns a ``FitResult``: ``step`` (steps trained), ``best_score`` and ``best_step`` (the best
    validation, whose weights the run's best checkpoint holds and the test scored), ``stopped_early``.
    The run draws its randomness from the global generators seeded with ``train.seed``; the caller's
    Python, NumPy and torch random states are the same after the call as before it.
    """
    from posecast.config import apply_overrides, config_from_dict, load_config
    from posecast.training.experiment import train_experiment
    from posecast.training.resume import check_resume, stored_config

    overrides = list(overrides) + ([f"data.store={Path(data).resolve()}"] if data is not None else [])
    if resume:
        stored = stored_config(out)
        try:
            stored = config_from_dict(stored)
        except InputError as err:
            raise InputError(f"{RunFolder(out).last}: {err}") from None
        cfg = apply_overrides(stored, overrides) if preset is None else load_config(preset, overrides)
        check_resume(out, stored, cfg)
    elif preset is None:
        raise InputError("train needs PRESET_OR_YAML and --out RUN (or --resume RUN)")
    else:
        cfg = load_config(preset, overrides)
    return train_experiment(cfg, run_dir=out, resume=resume, evaluate=evaluate, progress=progress)


def evaluate(
    forecaster_or_run: Forecaster | str | Path,
    *,
    protocol: str,
    data,
    target_frames: int | None = None,
    **options,
) -> dict:
    """Score a :class:`~posecast.forecaster.Forecaster`, or a checkpoint or run folder (read by :func:`load`),
    on the test windows of ``protocol`` (:func:`list_protocols`) from ``data`` (a prepared store, a raw
    H3.6M or CMU folder, or ``"synthetic"``); ``posecast evaluate``. Returns the ``posecast score --json``
    dict (``until``, ``per_frame``, … in the protocol's units). A stochastic protocol (``humaneva-dlow``,
    ``h36m-dlow``) takes ``samples`` (K futures a window, default the protocol's 50), ``seed`` (the noise; the
    same seed, the same futures) and FID's ``fid_classifier``, ``fid_state``, ``fid_draws``; its result holds
    both averaging rules and every window's values (docs/protocols/stochastic.md)."""
    from posecast.evaluation.runner import evaluate_forecaster
    from posecast.forecaster import Forecaster

    if isinstance(forecaster_or_run, Forecaster):
        forecaster = forecaster_or_run
    elif isinstance(forecaster_or_run, (str, os.PathLike)):
        forecaster = Forecaster.load(forecaster_or_run)
    else:
        raise TypeError(
            f"evaluate takes a Forecaster or the path of a run or checkpoint, not {type(forecaster_or_run).__name__}"
        )
    return evaluate_forecaster(forecaster, data, protocol, target_frames=target_frames, **options)


def _read_released(path: Path, importer) -> dict:
    """The released file with ``weights_only``; an importer's ``numpy_scalars`` (the authors' ``err``) are data,
    not code."""
    import numpy as np  # here, as in every function of this module: `posecast score` loads no model code
    import torch

    from posecast.fileio import load_torch_file

    if not importer.numpy_scalars:
        return load_torch_file(path, what=importer.what)
    scalar = np._core.multiarray.scalar
    dtypes = [type(np.dtype(t)) for t in (np.float64, np.float32, np.int64)]
    # pickles of numpy < 2 name the scalar numpy.core.multiarray.scalar
    with torch.serialization.safe_globals([scalar, (scalar, "numpy.core.multiarray.scalar"), np.dtype, *dtypes]):
        return load_torch_file(path, what=f"{importer.what} checkpoint")


def import_model(kind: str, checkpoint: str | Path, *, out: str | Path) -> Path:
    """Turn another project's released weights into a posecast run folder; ``posecast import``.

    ``simlpe``: siMLPe's H3.6M ``state_dict`` (``h36m_model_40000.pth``; key names
    ``motion_transformer.transformer.N`` or ``motion_mlp.mlps.N``). ``ltd``, ``hisrep``: the authors'
    ``ckpt_best.pth.tar`` (``{"epoch", "lr", "err", "state_dict", "optimizer"}``, or the bare ``state_dict``;
    ``module.`` keys of DataParallel too), checked key by key and shape by shape. ``stars``: STARS's released
    ``humaneva_0500.p`` or ``h36m_0500.p`` (plain pickles read by a restricted unpickler), a run of
    ``humaneva/stars`` or ``h36m-pos/stars`` as the file's anchors say. Files are read with ``weights_only`` (or that
    unpickler): nothing in them runs. ``out`` gets ``config.yaml`` (the resolved preset of the model's
    ``Importer``, ``posecast.models.manifest.known_importers()``) and ``checkpoints/best.pt``, which
    ``Forecaster.load``, ``posecast evaluate``, ``render``, ``view`` and ``report`` read like a trained run's.
    Returns the checkpoint.
    """
    from posecast.models.manifest import known_importers  # torch-free: an unknown kind fails before torch loads

    if kind not in known_importers():
        raise unknown_name("import", kind, known_importers())
    checkpoint, out = Path(checkpoint), Path(out)
    run = RunFolder(out)
    for folder in (run.checkpoints, run.path):
        check_writable(folder, folder=True, what="run folder")
    created = [folder for folder in run.folders if not folder.exists()]
    try:
        with exclusive_lock(run.lock, what=f"run folder {out}"):
            clean_temp_files(run.checkpoints)  # what a killed import left (.best.pt.*.tmp)
            _check_import_target(run)
            forecaster, cfg = _released_forecaster(kind, checkpoint)
            return _write_imported_run(run, forecaster, cfg)
    finally:
        for folder in created:  # a failed import leaves no folder it made (one that holds the new run is kept)
            with contextlib.suppress(OSError):
                folder.rmdir()


def _check_import_target(run: RunFolder) -> None:
    """``--out`` is new, empty, or a folder this import may fill: a user's own files are never replaced."""
    if run.best.exists():
        raise InputError(f"{run.path}: already holds a run ({run.best.relative_to(run.path)}); choose another --out")
    if not run.path.is_dir():
        return
    others = sorted(p.name for p in run.path.iterdir() if p != run.lock and p != run.checkpoints)
    others += [f"checkpoints/{p.name}" for p in run.checkpoints.iterdir()] if run.checkpoints.is_dir() else []
    if others:
        shown = ", ".join(others[:3]) + (", …" if len(others) > 3 else "")
        raise InputError(f"{run.path}: not empty and not a run folder (holds {shown}); choose a new or empty --out")


def _released_forecaster(kind: str, checkpoint: Path):
    """The released weights of ``kind`` as a :class:`Forecaster` (every tensor checked finite), and its config."""
    import hashlib  # here, as in every function of this module: `posecast score` loads no model code

    import torch

    from posecast.config import load_config
    from posecast.data.datasets import get_dataset
    from posecast.data.normalization import Normalizer
    from posecast.forecaster import Forecaster
    from posecast.models import build_model, check_finite_weights, model_entry

    importer = model_entry(kind).importer
    state = importer.read(checkpoint) if importer.read is not None else _read_released(checkpoint, importer)
    preset = importer.preset if importer.preset_of is None else importer.preset_of(state, source=str(checkpoint))
    cfg = load_config(preset)
    dataset = get_dataset(cfg.data.dataset)  # the preset's dataset: its skeleton and protocol rate
    skeleton = dataset.skeleton
    with torch.random.fork_rng():  # the weights are overwritten: building must not move the caller's RNG
        model = build_model(cfg.model, skeleton=skeleton, rep=cfg.data.representation)
    info = importer.load(model, state, source=str(checkpoint), what=importer.what) or {}
    check_finite_weights(model, source=str(checkpoint))
    model.eval()
    normalizer = Normalizer.identity(model.feature_size)  # the models read raw metres
    sha = hashlib.sha256(checkpoint.read_bytes()).hexdigest()
    # "preset" labels the run in reports: not cfg.name, or the released model would be averaged with trained seeds
    meta = {
        "dataset": cfg.data.dataset,
        "fps": dataset.fps,
        "preset": f"{kind}-released",
        "seed": None,
        "imported_from": {"kind": kind, "file": checkpoint.name, "sha256": sha, **info},
    }
    forecaster = Forecaster(
        model, model_config=cfg.model, skeleton=skeleton, rep=cfg.data.representation, normalizer=normalizer, meta=meta
    )
    return forecaster, cfg


def _write_imported_run(run: RunFolder, forecaster: Forecaster, cfg) -> Path:
    """``best.pt``, then ``config.yaml``; a failure (a full disk) removes both, so no half run stays."""
    from posecast.fileio import atomic_write_text  # here, as in every function of this module

    try:
        best = forecaster.save(run.best, extra={"config": cfg.to_dict(), "step": 0, "score": float("nan")})
        atomic_write_text(run.config, cfg.to_yaml())
    except BaseException:
        for path in (run.config, run.best):
            path.unlink(missing_ok=True)
        raise
    return best
