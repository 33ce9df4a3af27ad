"""The moving average of the weights (``train.ema``): the update sequence written out, the swap in and out, and
the trainer's use of it — validated, saved as the checkpoints' weights, the trained ones kept beside them."""

from __future__ import annotations

import torch
from torch import nn
from torch.testing import assert_close

from posecast.fileio import load_torch_file
from posecast.training.config import TrainConfig
from posecast.training.ema import WeightAverage
from posecast.training.trainer import Trainer

from .test_trainer import Batches, Linear, _mse


def _set(layer: nn.Linear, value: float) -> None:
    with torch.no_grad():
        layer.weight.fill_(value)
        layer.bias.fill_(-value)


def test_the_average_copies_for_start_updates_then_decays_as_written_out():
    layer = nn.Linear(2, 1)
    _set(layer, 1.0)
    ema = WeightAverage(layer, decay=0.9, start=2)
    weights = [2.0, 3.0, 5.0, 7.0, 11.0]  # the trained weight after each of five optimiser steps
    # updates 1, 2 copy; then w̄ ← 0.9·w̄ + 0.1·w: 0.9·3 + 0.5 = 3.2, 0.9·3.2 + 0.7 = 3.58, 0.9·3.58 + 1.1 = 4.322
    expected = [2.0, 3.0, 3.2, 3.58, 4.322]
    for w, e in zip(weights, expected):
        _set(layer, w)
        ema.update(layer)
        assert_close(ema.weights()["weight"], torch.full((1, 2), e))
        assert_close(ema.weights()["bias"], torch.full((1,), -e))
    assert ema.updates == 5


def test_applied_swaps_the_average_in_and_puts_the_trained_weights_back_exactly():
    layer = nn.Linear(3, 2)
    ema = WeightAverage(layer, decay=0.5)
    trained = {k: v.clone() for k, v in layer.state_dict().items()}
    with torch.no_grad():
        layer.weight.add_(1.0)
    ema.update(layer)  # w̄ = (w + w + 1) / 2
    after = {k: v.clone() for k, v in layer.state_dict().items()}
    with ema.applied(layer):
        assert_close(layer.weight, trained["weight"] + 0.5)
    for key, value in after.items():
        assert_close(layer.state_dict()[key], value, rtol=0, atol=0)
    state = ema.state_dict()
    other = WeightAverage(nn.Linear(3, 2), decay=0.5)
    other.load_state_dict(state)
    assert other.updates == 1 and all(torch.equal(other.weights()[k], v) for k, v in ema.weights().items())


def _trainer(run_dir, **overrides) -> Trainer:
    cfg = TrainConfig(
        **{"lr": 0.05, "max_steps": 12, "validate_every": 4, "checkpoint_every": 4, "patience": 0, **overrides}
    )
    torch.manual_seed(0)
    seen = []

    def validate(model) -> float:
        seen.append(model.layer.weight.detach().clone())
        return float(model.layer.weight.sub(2 * torch.eye(3)).abs().sum())

    trainer = Trainer(
        Linear(), batches=Batches(), config=cfg, run_dir=run_dir, loss_fn=_mse, validate_fn=validate, progress=False
    )
    trainer.seen = seen
    return trainer


def test_the_trainer_validates_saves_and_ends_with_the_average(tmp_path):
    trainer = _trainer(tmp_path / "ema", ema=0.8, ema_start=3)
    plain = _trainer(tmp_path / "plain")
    trainer.fit(), plain.fit()
    last = load_torch_file(tmp_path / "ema" / "checkpoints" / "last.pt")
    trained, average = last["train"]["model"], last["model"]
    # the trained weights follow the same steps as without an average; the average is another tensor
    assert_close(
        trained["layer.weight"],
        load_torch_file(tmp_path / "plain" / "checkpoints" / "last.pt")["model"]["layer.weight"],
    )
    assert not torch.equal(trained["layer.weight"], average["layer.weight"])
    assert last["train"]["ema_updates"] == 12
    assert_close(trainer.seen[-1], average["layer.weight"], rtol=0, atol=0)  # validation saw the average
    best = load_torch_file(tmp_path / "ema" / "checkpoints" / "best.pt")
    assert any(torch.equal(best["model"]["layer.weight"], seen) for seen in trainer.seen)
    assert_close(trainer.model.layer.weight, best["model"]["layer.weight"], rtol=0, atol=0)  # restored: the average


def test_without_best_the_run_ends_with_the_last_average(tmp_path):
    trainer = _trainer(tmp_path, ema=0.8, restore_best=False)
    trainer.fit()
    assert not (tmp_path / "checkpoints" / "best.pt").exists()
    last = load_torch_file(tmp_path / "checkpoints" / "last.pt")
    assert_close(trainer.model.layer.weight, last["model"]["layer.weight"], rtol=0, atol=0)
    assert not torch.equal(last["model"]["layer.weight"], last["train"]["model"]["layer.weight"])
