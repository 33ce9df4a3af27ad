"""``train.init_from``: a fresh run starts from another run's weights (the model's ``start_from``), read once."""

from __future__ import annotations

import torch

from posecast.fileio import load_torch_file
from posecast.training.experiment import build_trainer, train_experiment


def test_a_fresh_run_starts_from_the_named_runs_weights_and_a_resume_does_not_read_them(tiny_config, tmp_path):
    first = tmp_path / "first"
    train_experiment(tiny_config("train.max_steps=2"), run_dir=first, evaluate=False, progress=False)
    best = load_torch_file(first / "checkpoints" / "best.pt")["model"]  # a run folder means its best weights
    cfg = tiny_config(f"train.init_from={first}", "train.max_steps=2")
    trainer, _, _ = build_trainer(cfg, run_dir=tmp_path / "second", progress=False)
    for key, value in trainer.model.state_dict().items():
        assert torch.equal(value, best[key]), key
    trainer.fit()
    (first / "checkpoints" / "best.pt").unlink()  # gone: the resume reads the second run's own checkpoint
    resumed, _, _ = build_trainer(cfg, run_dir=tmp_path / "second", resume=True, progress=False)
    assert resumed.resume() == 2
