"""Adding a backbone is one file plus tests: a toy backbone, with its own options dataclass and a few
lines of nn, registered here, trains, evaluates, reports and views through the CLI (in-process)."""

from __future__ import annotations

import json
from dataclasses import dataclass

import pytest
import torch
from torch import nn

from posecast.cli import main
from posecast.config import load_config
from posecast.data.synthetic import write_synthetic_store
from posecast.errors import InputError
from posecast.models import MotionModel, build_head, build_model, list_models, register_model, unregister_model
from posecast.models.base import ModelOutput
from posecast.models.options import Options, positive


@dataclass(frozen=True)
class ToyConfig(Options):
    hidden: int = positive(8)


class Toy(MotionModel):
    """Every future frame moves on from the last seed frame by k times one learned step: ``x_t + k·head(MLP(x_t))``."""

    def __init__(self, options: ToyConfig, *, head, skeleton, rep):
        super().__init__(skeleton=skeleton, rep=rep, head=head)
        self.body = nn.Sequential(nn.Linear(self.feature_size, options.hidden), nn.ReLU())
        self.head = build_head(head, context_size=options.hidden, skeleton=skeleton, rep=rep)

    def predict(self, seed: torch.Tensor, num_frames: int) -> torch.Tensor:
        self._check(seed)
        last = seed[:, -1:]  # (B, 1, N)
        steps = torch.arange(1, num_frames + 1, dtype=seed.dtype, device=seed.device)[None, :, None]  # (1, T, 1)
        return last + steps * self.head(self.body(last))

    def forward(self, seed: torch.Tensor, target: torch.Tensor) -> ModelOutput:
        return ModelOutput(self.predict(seed, target.shape[1]), target, seed.new_zeros(()))


@pytest.fixture
def toy():
    register_model("toy", options=ToyConfig, representations=("rotmat", "quat", "expmap"))(Toy)
    try:
        yield "toy"
    finally:
        unregister_model("toy")


@pytest.fixture(scope="module")
def store(tmp_path_factory):
    path = tmp_path_factory.mktemp("data") / "synthetic"
    write_synthetic_store(path, num_sequences=12, seed=0, length=200)
    return path


TRAIN = [
    "model.backbone=toy",
    "model.toy.hidden=6",
    "model.head=dense",
    "model.dense.hidden=5",
    "train.max_steps=4",
    "train.validate_every=2",
    "train.checkpoint_every=2",
    "train.device=cpu",
]


def test_a_registered_backbone_trains_evaluates_reports_and_views(toy, store, tmp_path, capsys):
    assert "toy" in list_models() and load_config("synthetic/rnn-spl", TRAIN).model.options == ToyConfig(6)
    run = tmp_path / "run"
    argv = ["train", "synthetic/rnn-spl", *TRAIN, "--data", str(store), "--out", str(run), "--no-progress"]
    assert main(argv) == 0
    trained = json.loads((run / "eval" / "amass-spl.json").read_text())
    stored = torch.load(run / "checkpoints" / "best.pt", weights_only=True)["forecaster"]["model_config"]
    assert (stored["backbone"], stored["toy"], stored["dense"]) == ("toy", {"hidden": 6}, {"hidden": 5})

    scores = tmp_path / "eval.json"
    best = str(run / "checkpoints" / "best.pt")
    assert main(["evaluate", best, "--protocol", "amass-spl", "--data", str(store), "--json", str(scores)]) == 0
    assert json.loads(scores.read_text())["per_frame"] == trained["per_frame"]

    report = tmp_path / "report"
    assert main(["report", str(run), "--out", str(report)]) == 0
    assert "synthetic/rnn-spl" in (report / "report.md").read_text()

    page = tmp_path / "view.html"
    assert (
        main(["view", str(run), "--data", str(store), "--protocol", "amass-spl", "--windows", "1", "--out", str(page)])
        == 0
    )
    assert page.stat().st_size > 0

    capsys.readouterr()
    assert main(["list", "models"]) == 0
    assert "toy" in capsys.readouterr().out


def test_a_backbone_refuses_the_representations_it_did_not_register(toy):
    model = load_config("synthetic/rnn-spl", TRAIN).model
    with pytest.raises(InputError, match=r"model 'toy' supports .*'expmap'\], not rep='xyz'"):
        build_model(model, skeleton="h36m", rep="xyz")


def test_an_unregistered_backbone_is_gone_from_the_schema(store):
    with pytest.raises(InputError, match="'model.backbone': Invalid value 'toy'"):
        load_config("synthetic/rnn-spl", ["model.backbone=toy"])
    with pytest.raises(InputError, match="unknown key 'model.toy'"):
        load_config("synthetic/rnn-spl", ["model.toy.hidden=3"])
