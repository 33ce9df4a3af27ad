"""Runs written before the model options moved beside their models (a flat ``model`` section) still load:
their checkpoints rebuild the same forecaster, their stored configs read back as the nested layout."""

from __future__ import annotations

import torch

from posecast.config import config_from_dict, load_config
from posecast.data.normalization import Normalizer
from posecast.forecaster import Forecaster
from posecast.models import build_model, model_config

# What earlier posecast versions (one flat ModelConfig for every backbone) stored for synthetic/rnn-spl with
# model.hidden=16 model.embed=8 model.spl_hidden=4 (hand-written: the flat ModelConfig fields of that version).
FLAT = {
    "backbone": "rnn",
    "cell": "gru",
    "hidden": 16,
    "num_layers": 1,
    "embed": 8,
    "input_dropout": 0.1,
    "head": "spl",
    "head_hidden": 960,
    "spl_variant": "sparse",
    "spl_tree": "kinematic",
    "spl_tree_seed": 0,
    "spl_hidden": 4,
    "seq2seq_variant": "supervised",
    "teacher_forcing_ratio": 1.0,
    "teacher_forcing_decay": 0.98,
    "norm_penalty": 0.01,
    "simlpe_frames": 50,
    "simlpe_blocks": 48,
    "simlpe_out": 10,
    "simlpe_head_on": "coefficients",
}
NESTED = ["model.rnn.hidden=16", "model.rnn.embed=8", "model.spl.hidden=4"]


def test_a_checkpoint_with_a_flat_model_config_loads_the_same_forecaster(tmp_path):
    cfg = load_config("synthetic/rnn-spl", NESTED).model
    torch.manual_seed(0)
    model = build_model(cfg, skeleton="smpl", rep="rotmat")
    forecaster = Forecaster(model, model_config=cfg, skeleton="smpl", rep="rotmat", normalizer=Normalizer.identity(135))
    ckpt = torch.load(forecaster.save(tmp_path / "old.pt"), weights_only=True)
    ckpt["forecaster"]["model_config"] = dict(FLAT)  # as the previous version wrote it
    loaded = Forecaster.from_checkpoint(ckpt)
    assert loaded.model_config == cfg
    seed = 0.3 * torch.randn(2, 10, 24, 3)  # exp-maps of every SMPL joint
    torch.testing.assert_close(loaded.predict(seed, 4), forecaster.eval().predict(seed, 4), rtol=0, atol=0)


def test_a_stored_experiment_config_with_a_flat_model_section_reads_back_nested():
    nested = load_config("synthetic/rnn-spl", NESTED)
    stored = {**nested.to_dict(), "model": dict(FLAT)}
    assert config_from_dict(stored) == nested
    assert config_from_dict(nested.to_dict()) == nested
    assert model_config(FLAT) == nested.model
