"""Training the generative models (DLow's two stages, HumanMAC) on a positions store: the model's own objective
logged with its terms, stage 2 started from stage 1, bit-exact resume with the weights' average and the
independent sampler, the run without a protocol, and the built-in best-of-K validation written out."""

from __future__ import annotations

import json
import math
import shutil

import pytest
import torch
from torch import nn
from torch.testing import assert_close

from posecast.cli import main
from posecast.errors import InputError
from posecast.fileio import load_torch_file
from posecast.forecaster import Forecaster
from posecast.training.experiment import build_trainer, train_experiment
from posecast.training.losses import no_loss
from posecast.training.trainer import Trainer
from posecast.training.validation import SampleValidator

from .conftest import generative_overrides


def _log(run) -> list[dict]:
    return [json.loads(line) for line in (run / "log.jsonl").read_text().splitlines()]


def _steps(run) -> list[dict]:
    return [line for line in _log(run) if "loss" in line]


@pytest.mark.parametrize("preset", ["humaneva/dlow-vae", "humaneva/humanmac"])
def test_the_models_objective_is_the_loss_and_its_terms_are_logged(generative_config, tmp_path, preset):
    cfg = generative_config(preset, "train.max_steps=3")
    trainer, _, _ = build_trainer(cfg, run_dir=tmp_path, progress=False)
    assert trainer.loss_fn.func is no_loss
    trainer.fit()
    lines = _steps(tmp_path)
    assert [line["step"] for line in lines] == [1, 2, 3]
    for line in lines:
        terms = line["terms"]
        if "humanmac" in preset:  # the denoiser's MSE alone
            assert terms.keys() == {"mse"} and line["loss"] == pytest.approx(terms["mse"], rel=1e-6)
        else:  # Σ(Ŷ − Y)² + 1000·first-frame jump + β·KL, each over the batch
            assert terms.keys() == {"mse", "first_frame", "kl"}
            total = terms["mse"] + 1000 * terms["first_frame"] + 0.01 * terms["kl"]
            assert line["loss"] == pytest.approx(total, rel=1e-5)


def _stage_one(generative_config, run, *overrides):
    cfg = generative_config("humaneva/dlow-vae", "train.max_steps=4", *overrides)
    train_experiment(cfg, run_dir=run, evaluate=False, progress=False)
    return run


def test_stage_two_starts_from_the_stage_one_vae_and_trains_the_mapping_alone(generative_config, tmp_path):
    stage1 = _stage_one(generative_config, tmp_path / "vae")
    vae = {
        k: v for k, v in load_torch_file(stage1 / "checkpoints" / "last.pt")["model"].items() if k.startswith("vae.")
    }
    cfg = generative_config("humaneva/dlow", f"train.init_from={stage1}", "train.max_steps=4")
    trainer, _, _ = build_trainer(cfg, run_dir=tmp_path / "dlow", progress=False)
    mapping = [p for name, p in trainer.model.named_parameters() if name.startswith("mapping.")]
    assert trainer.optimizer.param_groups[0]["params"] == mapping  # Adam steps the mapping only
    before = {k: v.clone() for k, v in trainer.model.state_dict().items() if k.startswith("mapping.")}
    trainer.fit()
    after = trainer.model.state_dict()
    for key, value in vae.items():
        assert_close(after[key], value, rtol=0, atol=0, msg=key)  # loaded once, then frozen
    assert any(not torch.equal(after[k], v) for k, v in before.items())


def test_stage_two_without_a_stage_one_run_is_one_line_before_anything_is_written(generative_config, tmp_path):
    with pytest.raises(InputError, match=r"model.dlow.stage=dlow trains the mapping on a trained VAE: .*init_from"):
        train_experiment(generative_config("humaneva/dlow"), run_dir=tmp_path / "run", progress=False)
    assert not (tmp_path / "run").exists()
    other = tmp_path / "other"
    train_experiment(
        generative_config("humaneva/humanmac", "train.max_steps=2"), run_dir=other, evaluate=False, progress=False
    )
    with pytest.raises(InputError, match=r"other/checkpoints/last.pt: not a DLow VAE of this configuration"):
        train_experiment(generative_config("humaneva/dlow", f"train.init_from={other}"), run_dir=tmp_path / "run")
    assert not (tmp_path / "run").exists()


def _kill_and_resume(cfg, run, monkeypatch, *, kill_at: int, then=lambda: None):
    """Train ``cfg`` into ``run``, die before step ``kill_at + 1``, run ``then()``, resume to the end."""
    original = Trainer._train_step

    def killed(self):
        if self.step == kill_at:
            raise KeyboardInterrupt
        original(self)

    monkeypatch.setattr(Trainer, "_train_step", killed)
    first, _, _ = build_trainer(cfg, run_dir=run, progress=False)
    with pytest.raises(KeyboardInterrupt):
        first.fit()
    monkeypatch.setattr(Trainer, "_train_step", original)
    then()
    torch.manual_seed(321)  # a new process's random state: resume must restore the run's
    again, _, _ = build_trainer(cfg, run_dir=run, resume=True, progress=False)
    again.resume()
    again.fit()


def _assert_same_runs(a, b):
    ckpt_a, ckpt_b = load_torch_file(a / "checkpoints" / "last.pt"), load_torch_file(b / "checkpoints" / "last.pt")
    weights = [("model", ckpt_a["model"], ckpt_b["model"])]
    if "model" in ckpt_a["train"]:  # the trained weights beside their average
        weights.append(("train.model", ckpt_a["train"]["model"], ckpt_b["train"]["model"]))
        assert ckpt_a["train"]["ema_updates"] == ckpt_b["train"]["ema_updates"]
    for what, wa, wb in weights:
        for key in wa:
            assert_close(wa[key], wb[key], rtol=0, atol=0, msg=f"{what} {key}")
    strip = lambda lines: [{k: v for k, v in line.items() if k != "time"} for line in lines]  # noqa: E731
    assert strip(_log(a)) == strip(_log(b))


def test_a_humanmac_run_with_its_average_resumes_bit_for_bit(generative_config, tmp_path, monkeypatch):
    # dropout, the augmentation, t, the noise and the condition's coin all draw from torch's RNG; the average
    # starts after 3 copies, so the kill at 5 lands in its decaying part
    cfg = generative_config(
        "humaneva/humanmac", "train.max_steps=9", "train.validate_every=3", "train.checkpoint_every=3"
    )
    assert cfg.train.ema == 0.995 and cfg.model.humanmac.dropout > 0 and cfg.data.windows == "independent"
    train_experiment(cfg, run_dir=tmp_path / "full", evaluate=False, progress=False)
    _kill_and_resume(cfg, tmp_path / "cut", monkeypatch, kill_at=5)
    _assert_same_runs(tmp_path / "full", tmp_path / "cut")


def test_a_dlow_stage_two_run_resumes_bit_for_bit_without_reading_stage_one_again(
    generative_config, tmp_path, monkeypatch
):
    stage1 = _stage_one(generative_config, tmp_path / "vae")
    copy = tmp_path / "vae-copy"
    shutil.copytree(stage1, copy)
    cfg = generative_config("humaneva/dlow", "train.max_steps=6", "train.validate_every=2", "train.checkpoint_every=2")
    full = generative_config("humaneva/dlow", f"train.init_from={stage1}", *_budget(cfg))
    cut = generative_config("humaneva/dlow", f"train.init_from={copy}", *_budget(cfg))
    train_experiment(full, run_dir=tmp_path / "full", evaluate=False, progress=False)
    _kill_and_resume(cut, tmp_path / "cut", monkeypatch, kill_at=3, then=lambda: shutil.rmtree(copy))
    last = load_torch_file(tmp_path / "cut" / "checkpoints" / "last.pt")
    assert last["config"]["train"]["init_from"] == str(copy)  # gone now: the resume read the run's own weights
    _assert_same_runs(tmp_path / "full", tmp_path / "cut")


def _budget(cfg) -> list[str]:
    t = cfg.train
    return [
        f"train.max_steps={t.max_steps}",
        f"train.validate_every={t.validate_every}",
        f"train.checkpoint_every={t.checkpoint_every}",
    ]


def test_a_run_without_a_protocol_validates_with_best_of_k_and_writes_no_test(
    generative_config, positions_store, tmp_path, capsys
):
    cfg = generative_config("humaneva/humanmac", "eval.protocol=none", "train.validate_every=0", "train.max_steps=3")
    assert not cfg.train.restore_best  # the authors keep the last epoch
    result = train_experiment(cfg, run_dir=tmp_path / "a", evaluate=False, progress=False)
    validations = [line for line in _log(tmp_path / "a") if "validation" in line]
    assert [line["step"] for line in validations] == [3] and math.isfinite(result.best_score)  # at the end only
    assert not (tmp_path / "a" / "checkpoints" / "best.pt").exists() and not (tmp_path / "a" / "eval").exists()
    # the run's weights are its last average: what Forecaster.load gives and what the validation scored
    forecaster = Forecaster.load(tmp_path / "a")
    last = load_torch_file(tmp_path / "a" / "checkpoints" / "last.pt")
    for key, value in forecaster.model.state_dict().items():
        assert_close(value, last["model"][key], rtol=0, atol=0)
    tiny = generative_overrides("humaneva/humanmac", positions_store, "eval.protocol=none", "train.max_steps=2")
    argv = ["train", "humaneva/humanmac", *tiny, "--out", str(tmp_path / "b"), "--no-progress"]
    assert main(argv) == 0
    assert "no test: eval.protocol=none" in capsys.readouterr().out
    assert not (tmp_path / "b" / "eval").exists()


def test_without_a_protocol_a_rotation_model_is_refused(tiny_config, tmp_path):
    with pytest.raises(InputError, match=r"eval.protocol=none: only a positions model \(data.representation=xyz\)"):
        build_trainer(tiny_config("eval.protocol=none"), run_dir=tmp_path, progress=False)


class Futures(nn.Module):
    """A stand-in stochastic model: future k of a window is its last seed frame plus k·0.1 in every value."""

    def sample(self, seed, num_frames, num_samples, *, generator=None):
        k = torch.arange(num_samples, dtype=seed.dtype)[None, :, None, None] * 0.1  # (1, K, 1, 1)
        return (seed[:, -1][:, None, None] + k).expand(-1, num_samples, num_frames, -1)  # (B, K, T, N)


class _Forecaster:
    def __init__(self, model):
        from posecast.data.normalization import Normalizer

        self.model, self.device, self.normalizer = model, torch.device("cpu"), Normalizer.identity(6)


def test_the_built_in_criterion_is_the_mean_best_of_k_ade_written_out():
    g = torch.Generator().manual_seed(0)
    seed, target = torch.randn(5, 2, 6, generator=g), torch.randn(5, 4, 6, generator=g)
    validator = SampleValidator(seed, target, samples=3, batch=2)
    assert validator.metric == "best-of-3 ADE over 4 frames (m)"
    expected = 0.0
    for n in range(5):  # min over k of the mean over frames of the pose vector's distance
        per_k = []
        for k in range(3):
            future = seed[n, -1] + 0.1 * k
            per_k.append(sum(float(torch.linalg.vector_norm(future - target[n, t])) for t in range(4)) / 4)
        expected += min(per_k) / 5
    assert validator(_Forecaster(Futures())) == pytest.approx(expected, rel=1e-6)


# --------------------------------------------------------------------------- the staged HumanEva-I file


#: small networks (the authors' layers, narrower) and a budget of a few seconds
_SMALL = {
    "dlow": [
        "model.dlow.nz=16",
        "model.dlow.rnn=32",
        "model.dlow.mlp=32",
        "model.dlow.mlp_out=32",
        "model.dlow.samples=10",
        "model.dlow.map_mlp=32",
        "model.dlow.map_mlp_out=32",
        "eval.samples=10",
    ],
    "humanmac": ["model.humanmac.width=32", "model.humanmac.ffn=64", "model.humanmac.heads=4", "train.lr=1e-3"],
}


def _short(preset, store, run, *extra) -> list[float]:
    from posecast.config import load_config

    common = ["data.batch_size=16", "train.max_steps=30", "train.validate_every=0", "train.checkpoint_every=0"]
    small = _SMALL["dlow" if "dlow" in preset else "humanmac"]
    tail = ["train.log_every=1", "train.device=cpu", "model.humanmac.ddim_steps=5", "eval.validation_windows=2"]
    cfg = load_config(preset, [f"data.store={store}", *common, *small, *tail, *extra])
    train_experiment(cfg, run_dir=run, evaluate=False, progress=False)
    return [line["loss"] for line in _steps(run)]


def _lowered(losses: list[float]) -> bool:
    first, last = sum(losses[:5]) / 5, sum(losses[-5:]) / 5
    return last < 0.9 * first


def test_a_short_training_on_humaneva_windows_lowers_the_loss_of_both_dlow_stages(humaneva_store, tmp_path):
    vae = _short("humaneva/dlow-vae", humaneva_store, tmp_path / "vae")
    assert _lowered(vae), vae
    mapping = _short(
        "humaneva/dlow", humaneva_store, tmp_path / "dlow", f"train.init_from={tmp_path / 'vae'}", "train.lr=1e-3"
    )
    assert _lowered(mapping), mapping


def test_a_short_training_on_humaneva_windows_lowers_humanmacs_loss(humaneva_store, tmp_path):
    losses = _short("humaneva/humanmac", humaneva_store, tmp_path / "mac")
    assert _lowered(losses), losses
