"""The Python API: the same functions the command line runs."""

from __future__ import annotations

from pathlib import Path

from posecast.config import load_config
from posecast.errors import InputError
from posecast.evaluation.runner import evaluate_samples, zero_velocity_predictor
from posecast.evaluation.samples import protocol_samples
from posecast.evaluation.scoring import score
from posecast.fileio import load_npz
from posecast.forecaster import Forecaster
from posecast.training.experiment import evaluate_forecaster, train_experiment

__all__ = ["score", "score_file", "baseline", "train", "evaluate", "BASELINES"]

BASELINES = {"zero-velocity": zero_velocity_predictor}


def score_file(path: str | Path, *, protocol: str, skeleton: str | None = None, rep: str = "rotmat") -> dict:
    """Score an ``.npz`` with ``pred`` and ``target`` (N, T, J·D) and optional ``actions`` (N,)."""
    arrays = load_npz(path)
    missing = [key for key in ("pred", "target") if key not in arrays]
    if missing:
        raise InputError(f"{path}: missing array(s) {', '.join(missing)} (found: {', '.join(arrays) or 'none'})")
    try:
        return score(arrays["pred"], arrays["target"], protocol=protocol, skeleton=skeleton, rep=rep, actions=arrays.get("actions"))
    except InputError as err:
        raise InputError(f"{path}: {err}") from None


def baseline(name: str, *, protocol: str, data, target_frames: int | None = None) -> dict:
    """Score a parameter-free baseline on ``data`` (a store, a raw H3.6M folder, or ``"synthetic"``)."""
    if name not in BASELINES:
        raise InputError(f"unknown baseline {name!r}; expected one of {', '.join(BASELINES)}")
    samples = protocol_samples(data, protocol, target_frames=target_frames)
    return evaluate_samples(BASELINES[name], samples)


def train(preset: str | Path, overrides: tuple[str, ...] | list[str] = (), *, data: str | Path, out: str | Path):
    """Train a preset (or YAML file) with dotted overrides on a prepared store; ``posecast train``."""
    cfg = load_config(preset, [*overrides, f"data.store={Path(data).resolve()}"])
    return train_experiment(cfg, run_dir=out)


def evaluate(checkpoint: str | Path, *, protocol: str, data, target_frames: int | None = None) -> dict:
    """Score a checkpoint (or run folder) with a protocol; ``posecast evaluate``."""
    forecaster = Forecaster.load(checkpoint)
    return evaluate_forecaster(forecaster, data, protocol, target_frames=target_frames)
