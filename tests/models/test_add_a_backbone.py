"""Adding a backbone is one file plus tests: a toy backbone, with its own options dataclass and a few
lines of nn, registered here, trains, evaluates, reports and views through the CLI (in-process)."""

from __future__ import annotations

import json
from dataclasses import dataclass

import pytest
import torch
from torch import nn

from posecast.api import create_model, load
from posecast.cli import main
from posecast.config import load_config
from posecast.data.synthetic import write_synthetic_store
from posecast.errors import InputError
from posecast.models import (
    Importer,
    MotionModel,
    build_head,
    build_model,
    list_models,
    register_model,
    unregister_model,
)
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


# ------------------------------------------------------------------ released weights: the entry's importer


def _load_toy_weights(model: Toy, state: dict, *, source: str, what: str) -> dict:
    """The released file is the toy's own state dict; what it says goes into the run's ``imported_from``."""
    missing, unexpected = model.load_state_dict(state, strict=False)
    if missing or unexpected:
        raise InputError(f"{source}: not {what} (missing {missing}, unexpected {unexpected})")
    return {"tensors": len(state)}


@pytest.fixture
def released_toy(tmp_path):
    """A backbone whose entry carries an ``Importer``: its preset (a YAML file here) and how to read the file."""
    preset = tmp_path / "toy-released.yaml"
    preset.write_text(
        "base: synthetic/rnn-spl\n"
        "model: {backbone: toy_released, toy_released: {hidden: 6}, head: dense, dense: {hidden: 5}}\n"
    )
    importer = Importer(preset=str(preset), what="toy weights", load=_load_toy_weights)
    register_model("toy_released", options=ToyConfig, representations=("rotmat",), importer=importer)(Toy)
    try:
        yield "toy_released"
    finally:
        unregister_model("toy_released")


def test_a_registered_importer_turns_released_weights_into_a_run(released_toy, store, tmp_path, capsys):
    """``posecast import`` needs nothing but the entry's ``Importer``: the released file becomes a run folder
    whose best checkpoint holds the file's weights, and ``evaluate`` scores it like a trained run."""
    released = create_model(released_toy, rep="rotmat", head="dense", toy_released={"hidden": 6}, dense={"hidden": 5})
    weights = tmp_path / "released.pt"
    torch.save(released.state_dict(), weights)

    run = tmp_path / "run"
    assert main(["import", released_toy, str(weights), "--out", str(run)]) == 0
    assert "wrote" in capsys.readouterr().out
    forecaster = load(run)
    for name, tensor in released.state_dict().items():
        torch.testing.assert_close(forecaster.model.state_dict()[name], tensor, rtol=0, atol=0)
    assert forecaster.meta["imported_from"]["tensors"] == len(released.state_dict())

    scores = tmp_path / "eval.json"
    assert main(["evaluate", str(run), "--protocol", "amass-spl", "--data", str(store), "--json", str(scores)]) == 0
    assert json.loads(scores.read_text())["protocol"] == "amass-spl"
