"""Fixtures of the training tests: a small synthetic store and a tiny, fast experiment config."""

from __future__ import annotations

import pytest

from posecast.config import load_config
from posecast.data.synthetic import write_synthetic_store


@pytest.fixture(scope="session")
def synthetic_store(tmp_path_factory):
    """12 SMPL sequences of 200 frames at 60 fps: 10 train, 1 validation, 1 test (one 180-frame test window)."""
    path = tmp_path_factory.mktemp("data") / "synthetic"
    write_synthetic_store(path, num_sequences=12, seed=0, length=200)
    return path


@pytest.fixture
def tiny_config(synthetic_store):
    """``make(*overrides)``: synthetic/rnn-spl shrunk to a few seconds of CPU, on the synthetic store."""

    def make(*overrides: str):
        base = [
            f"data.store={synthetic_store}",
            "model.rnn.hidden=16",
            "model.rnn.embed=8",
            "model.seq2seq.hidden=16",
            "model.quaternet.hidden=16",
            "model.spl.hidden=4",
            "train.max_steps=8",
            "train.validate_every=4",
            "train.checkpoint_every=4",
            "train.log_every=2",
            "train.device=cpu",
        ]
        return load_config("synthetic/rnn-spl", [*base, *overrides])

    return make


@pytest.fixture(scope="session")
def positions_store(tmp_path_factory):
    """A HumanEva-I-layout positions store made here: smooth motion of 15 joints in metres at 60 Hz, three train
    subjects (two chunks of 100–140 frames each) and two test subjects (validation reads the test split)."""
    import numpy as np

    from posecast.data.prepare import prepare

    rng = np.random.default_rng(21)

    def chunk(frames: int) -> np.ndarray:
        t = np.arange(frames)[:, None, None] / 60.0
        freq, phase = rng.uniform(0.3, 1.2, (1, 15, 3)), rng.uniform(0, 2 * np.pi, (1, 15, 3))
        rest = rng.normal(scale=0.3, size=(1, 15, 3)) + [0.5, 1.0, 0.9]
        return (rest + 0.1 * np.sin(2 * np.pi * freq * t + phase)).astype(np.float32)

    data = {f"Train/S{k}": {f"Walking 1 chunk{c}": chunk(100 + 20 * c + k) for c in (0, 1)} for k in (1, 2, 3)}
    data |= {f"Validate/S{k}": {"Jog 1 chunk0": chunk(110 + k)} for k in (1, 2)}
    raw = tmp_path_factory.mktemp("humaneva-like") / "data_3d_humaneva15.npz"
    np.savez(raw, positions_3d=np.array(data, dtype=object))
    out = tmp_path_factory.mktemp("positions-store") / "store"
    prepare("humaneva", raw=raw, out=out, progress=False)
    return out


#: the generative presets shrunk to a few seconds of CPU (the models' own tiny sizes, K = 3)
TINY_GENERATIVE = {
    "dlow": [
        "model.dlow.nz=4",
        "model.dlow.rnn=8",
        "model.dlow.mlp=8",
        "model.dlow.mlp_out=6",
        "model.dlow.samples=3",
        "model.dlow.map_mlp=8",
        "model.dlow.map_mlp_out=6",
    ],
    "humanmac": [
        "model.humanmac.coefficients=3",
        "model.humanmac.blocks=2",
        "model.humanmac.width=8",
        "model.humanmac.ffn=12",
        "model.humanmac.heads=2",
        "model.humanmac.steps=20",
        "model.humanmac.ddim_steps=4",
        "train.ema_start=3",
    ],
}


def generative_overrides(preset: str, store, *extra: str) -> list[str]:
    """The overrides that shrink a humaneva/ generative preset to a few steps on ``store``, then ``extra``."""
    backbone = "dlow" if "dlow" in preset else "humanmac"
    return [
        f"data.store={store}",
        *TINY_GENERATIVE[backbone],
        "data.batch_size=4",
        "train.max_steps=8",
        "train.steps_per_epoch=2",
        "train.validate_every=4",
        "train.checkpoint_every=4",
        "train.log_every=1",
        "train.device=cpu",
        "eval.samples=3",
        "eval.validation_windows=3",
        *extra,
    ]


@pytest.fixture
def generative_config(positions_store):
    """``make(preset, *overrides)``: a humaneva/ generative preset shrunk to a few steps on the positions store."""

    def make(preset: str, *overrides: str):
        return load_config(preset, generative_overrides(preset, positions_store, *overrides))

    return make
