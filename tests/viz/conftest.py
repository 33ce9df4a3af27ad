"""Fixtures of the ``posecast view`` tests: a synthetic SMPL store, two checkpoints, predictions files, a page."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import torch

from posecast.data.normalization import Normalizer
from posecast.data.synthetic import write_synthetic_store
from posecast.forecaster import Forecaster
from posecast.models import build_model, model_config
from posecast.rotations import expmap_to_rotmat
from posecast.skeleton import get_skeleton


def make_store(folder: Path):
    """20 synthetic SMPL sequences of 400 frames: 2 test sequences, 4 amass-spl windows."""
    return write_synthetic_store(folder, num_sequences=20, seed=0, length=400)


def make_checkpoints(folder: Path) -> list[Path]:
    """A zero-velocity and an untrained small RNN checkpoint on SMPL rotmat."""
    torch.manual_seed(0)
    skel = get_skeleton("smpl")
    paths = []
    configs = {
        "zero-velocity": model_config(backbone="zero_velocity"),
        "rnn": model_config(backbone="rnn", head="dense", rnn={"hidden": 16, "embed": 16}, dense={"hidden": 16}),
    }
    for name, cfg in configs.items():
        model = build_model(cfg, skeleton="smpl", rep="rotmat")
        normalizer = Normalizer("none").fit(np.zeros((4, skel.num_major * 9), np.float32))
        forecaster = Forecaster(model, model_config=cfg, skeleton="smpl", rep="rotmat", normalizer=normalizer)
        paths.append(forecaster.save(folder / f"{name}.pt"))
    return paths


def make_predictions(
    path: Path, *, n: int = 3, seed_frames: int = 5, frames: int = 7, rng_seed: int = 0, target_seed: int = 0
) -> Path:
    """A predictions file of the 'posecast score' layout (SMPL rotmat of the major joints) with actions."""
    skel = get_skeleton("smpl")

    def flat(rng, t):
        rot = expmap_to_rotmat(torch.as_tensor(rng.normal(scale=0.3, size=(n, t, skel.num_major, 3))))
        return rot.reshape(n, t, -1).numpy()

    truth_rng = np.random.default_rng(target_seed)
    target, seed = flat(truth_rng, frames), flat(truth_rng, seed_frames)
    pred = flat(np.random.default_rng(100 + rng_seed), frames)
    np.savez(path, pred=pred, target=target, seed=seed, actions=np.array(["walking", "walking", "eating"][:n]))
    return path


@pytest.fixture(scope="session")
def view_inputs(tmp_path_factory) -> dict:
    """``{"store", "checkpoints", "page"}``: a store, two checkpoints and the page of their predictions."""
    from posecast.evaluation.viewer import view

    folder = tmp_path_factory.mktemp("view")
    store = make_store(folder / "store")
    checkpoints = make_checkpoints(folder)
    page = view(checkpoints, out=folder / "view.html", data=str(store.path), protocol="amass-spl", echo=lambda _: None)
    return {"store": store, "checkpoints": checkpoints, "page": page}


@pytest.fixture()
def predictions_file(tmp_path) -> Path:
    return make_predictions(tmp_path / "pred.npz")


@pytest.fixture()
def predictions_maker():
    """:func:`make_predictions`, for tests that need several files."""
    return make_predictions


@pytest.fixture(scope="session")
def futures_inputs(tmp_path_factory, small_humaneva_store, tiny_stars) -> dict:
    """``{"store", "checkpoint", "page"}``: a HumanEva-I-shaped store, a tiny STARS checkpoint (50 futures a window)
    and the page of its futures beside the zero-velocity baseline on 4 windows of ``humaneva-dlow``."""
    from posecast.evaluation.viewer import view

    folder = tmp_path_factory.mktemp("view-futures")
    checkpoint = tiny_stars().save(folder / "stars.pt")
    page = view(
        [checkpoint],
        out=folder / "futures.html",
        data=str(small_humaneva_store),
        protocol="humaneva-dlow",
        baselines=["zero-velocity"],
        windows=4,
        echo=lambda _: None,
    )
    return {"store": small_humaneva_store, "checkpoint": checkpoint, "page": page}
