"""The optimisation loop, with a stand-in model and batch source, and on the synthetic store."""

from __future__ import annotations

import json
import math

import pytest
import torch
from torch import nn

from posecast.fileio import load_torch_file
from posecast.models import ModelOutput
from posecast.training.config import TrainConfig
from posecast.training.experiment import build_trainer
from posecast.training.trainer import Trainer, TrainingDiverged


class Linear(nn.Module):
    """A one-layer stand-in that predicts the target from the last seed frame; ``poison_at`` makes NaN."""

    def __init__(self, size: int = 3, poison_at: int | None = None):
        super().__init__()
        self.layer = nn.Linear(size, size)
        self.calls, self.poison_at = 0, poison_at

    def forward(self, seed, target):
        self.calls += 1
        pred = self.layer(seed[:, -1:]).expand_as(target)
        if self.calls == self.poison_at:
            pred = pred * float("nan")
        return ModelOutput(pred, target, pred.new_zeros(()))


class Batches:
    """Seeded random batches: target = 2 · last seed frame."""

    def __init__(self):
        self.generator = torch.Generator().manual_seed(0)

    def next_batch(self):
        seed = torch.randn(4, 2, 3, generator=self.generator)
        return seed, (2 * seed[:, -1:]).expand(4, 2, 3)

    def state_dict(self):
        return {"g": self.generator.get_state()}

    def load_state_dict(self, state):
        self.generator.set_state(state["g"])


def _mse(pred, target):
    return (pred - target).square().mean()


def _trainer(tmp_path, model, **overrides):
    cfg = TrainConfig(
        **{
            "lr": 0.05,
            "max_steps": 30,
            "validate_every": 10,
            "checkpoint_every": 5,
            "patience": 3,
            "log_every": 5,
            **overrides,
        }
    )
    torch.manual_seed(0)
    return Trainer(
        model,
        batches=Batches(),
        config=cfg,
        run_dir=tmp_path,
        loss_fn=_mse,
        validate_fn=lambda m: float(m.layer.weight.sub(2 * torch.eye(3)).abs().sum()),
        progress=False,
    )


def test_stand_in_learns_and_logs(tmp_path):
    model = Linear()
    result = _trainer(tmp_path, model).fit()
    assert result.step == 30 and result.best_step == 30
    lines = [json.loads(line) for line in (tmp_path / "log.jsonl").read_text().splitlines()]
    losses = [line["loss"] for line in lines if "loss" in line and "validation" not in line]
    assert losses[-1] < 0.2 * losses[0]
    assert [line["validation"] for line in lines if "validation" in line] == sorted(
        line["validation"] for line in lines if "validation" in line
    )[::-1]
    assert {"last.pt", "best.pt"} <= {p.name for p in (tmp_path / "checkpoints").iterdir()}


def test_nan_loss_stops_and_keeps_the_last_good_checkpoint(tmp_path):
    model = Linear(poison_at=8)
    trainer = _trainer(tmp_path, model)
    with pytest.raises(TrainingDiverged, match=r"step 8.*last\.pt"):
        trainer.fit()
    last = load_torch_file(tmp_path / "checkpoints" / "last.pt")
    assert last["train"]["step"] == 5 and all(torch.isfinite(v).all() for v in last["model"].values())
    assert all(torch.isfinite(p).all() for p in model.parameters())  # the NaN step never reached the weights
    assert json.loads((tmp_path / "log.jsonl").read_text().splitlines()[-1])["diverged"] is True


def test_early_stopping_restores_the_best_weights(tmp_path):
    scores = iter([5.0, 4.0, 4.5, 4.6, 4.7, 1.0])  # best at the 2nd validation, then 3 bad rounds
    model = Linear()
    cfg = TrainConfig(lr=0.01, max_steps=60, validate_every=2, checkpoint_every=2, patience=3, log_every=1)
    seen = {}

    def validate(m):
        score = next(scores)
        seen[score] = {k: v.clone() for k, v in m.state_dict().items()}
        return score

    trainer = Trainer(
        model, batches=Batches(), config=cfg, run_dir=tmp_path, loss_fn=_mse, validate_fn=validate, progress=False
    )
    result = trainer.fit()
    assert result.stopped_early and result.step == 10 and result.best_step == 4 and result.best_score == 4.0
    for key, value in model.state_dict().items():
        torch.testing.assert_close(value, seen[4.0][key])


def test_an_epoch_is_the_batch_sources_pass_unless_configured(tmp_path):
    class Pass(Batches):
        def steps_per_epoch(self):
            return 7

    class Decaying(Linear):
        epochs = 0

        def on_epoch_end(self):
            self.epochs += 1

    make = lambda **kw: Trainer(
        Decaying(),
        batches=Pass(),
        config=TrainConfig(max_steps=21, validate_every=0, **kw),  # noqa: E731
        run_dir=tmp_path,
        loss_fn=_mse,
        progress=False,
    )
    trainer = make(decay="epoch", decay_rate=0.5)
    assert trainer.steps_per_epoch == 7  # not one step: per-epoch decays would run 7× too fast
    trainer.fit()
    assert trainer.model.epochs == 3 and trainer._lr() == pytest.approx(1e-3 * 0.5**3)
    assert make(steps_per_epoch=4).steps_per_epoch == 4


def test_model_without_parameters_is_only_validated(tmp_path):
    class Still(nn.Module):
        def forward(self, seed, target):
            return ModelOutput(target, target, target.new_zeros(()))

    trainer = Trainer(
        Still(),
        batches=Batches(),
        config=TrainConfig(max_steps=10),
        run_dir=tmp_path,
        loss_fn=_mse,
        validate_fn=lambda m: 3.0,
        progress=False,
    )
    result = trainer.fit()
    assert (result.step, result.best_score) == (0, 3.0)


# --- the real pieces on the synthetic store ---------------------------------------------------
def _weights(path):
    return load_torch_file(path)["model"]


def test_short_training_lowers_the_loss_and_validation(tiny_config, tmp_path):
    cfg = tiny_config("train.max_steps=30", "train.validate_every=10", "model.rnn.input_dropout=0")
    trainer, forecaster, _ = build_trainer(cfg, run_dir=tmp_path, progress=False)
    trainer.fit()
    lines = [json.loads(line) for line in (tmp_path / "log.jsonl").read_text().splitlines()]
    losses = [line["loss"] for line in lines if "loss" in line]
    vals = [line["validation"] for line in lines if "validation" in line]
    assert losses[-1] < 0.8 * losses[0], losses
    assert vals[-1] < vals[0], vals
    assert (tmp_path / "config.yaml").read_text().startswith("name: synthetic/rnn-spl")


@pytest.mark.parametrize("workers", [0, 1])
def test_resume_after_a_kill_gives_the_same_weights(tiny_config, tmp_path, monkeypatch, workers):
    cfg = tiny_config(
        "train.max_steps=10", "train.validate_every=3", "train.checkpoint_every=3", f"train.num_workers={workers}"
    )  # dropout stays on: its RNG state must resume too
    full, _, _ = build_trainer(cfg, run_dir=tmp_path / "full", progress=False)
    full.fit()

    original = Trainer._train_step

    def killed_after_seven(self):
        if self.step == 7:
            raise KeyboardInterrupt  # the process dies between checkpoints (last.pt is at step 6)
        original(self)

    monkeypatch.setattr(Trainer, "_train_step", killed_after_seven)
    first, _, _ = build_trainer(cfg, run_dir=tmp_path / "cut", progress=False)
    with pytest.raises(KeyboardInterrupt):
        first.fit()
    first.batches.close()
    monkeypatch.setattr(Trainer, "_train_step", original)
    torch.manual_seed(123)  # the new process's random state is whatever: resume must restore it

    again, _, _ = build_trainer(cfg, run_dir=tmp_path / "cut", resume=True, progress=False)
    assert again.resume() == 6
    again.fit()
    for name in ("last.pt", "best.pt"):
        a, b = _weights(tmp_path / "full" / "checkpoints" / name), _weights(tmp_path / "cut" / "checkpoints" / name)
        for key in a:
            torch.testing.assert_close(a[key], b[key], rtol=0, atol=0, msg=f"{name} {key}")
    full_log = (tmp_path / "full" / "log.jsonl").read_text().splitlines()
    cut_log = (tmp_path / "cut" / "log.jsonl").read_text().splitlines()
    strip = lambda lines: [{k: v for k, v in json.loads(x).items() if k != "time"} for x in lines]  # noqa: E731
    assert strip(full_log) == strip(cut_log)


def test_loss_auto_uses_the_models_default(tiny_config, tmp_path):
    cfg = tiny_config("train.loss=auto", "train.max_steps=2")
    trainer, _, _ = build_trainer(cfg, run_dir=tmp_path, progress=False)
    assert trainer.loss_fn.func.__name__ == "joint_wise_loss"
    assert math.isfinite(trainer.fit().best_score)


@pytest.mark.parametrize(
    "overrides",
    [
        [
            "model.backbone=seq2seq",
            "model.seq2seq.variant=sampling",
            "data.representation=expmap",
            "train.loss=joint_wise",
        ],
        [
            "model.backbone=quaternet",
            "model.quaternet.num_layers=2",
            "model.spl.hidden=4",
            "data.representation=quat",
            "data.normalization=none",
            "train.loss=euler",
            "train.decay=epoch",
            "train.decay_rate=0.96",
            "train.clip=0.1",
        ],
        ["model.backbone=rnn", "model.head=dense", "model.dense.hidden=8", "train.loss=mse"],
        ["model.backbone=zero_velocity"],
    ],
)
def test_every_backbone_trains_a_few_steps(tiny_config, tmp_path, overrides):
    cfg = tiny_config("train.max_steps=3", "train.validate_every=3", *overrides)
    trainer, forecaster, _ = build_trainer(cfg, run_dir=tmp_path, progress=False)
    result = trainer.fit()
    assert math.isfinite(result.best_score)
    assert result.step == (0 if cfg.model.backbone == "zero_velocity" else 3)
