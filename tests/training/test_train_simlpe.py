"""siMLPe's training recipe (docs/models/simlpe.md#presets) in the trainer: every h36m3d/simlpe* preset trains a
few steps on a small H3.6M store; piecewise lr, Adam's weight decay, all windows with time reversal; a fixed
seed gives the same numbers and a resumed run the same weights."""

from __future__ import annotations

import json
import warnings

import pytest
import torch

from posecast.config import list_presets, load_config
from posecast.training.experiment import build_trainer
from posecast.training.trainer import Trainer

pytestmark = pytest.mark.filterwarnings("ignore::UserWarning")  # the small store lacks most actions

SIMLPE_PRESETS = [p for p in list_presets() if p.startswith("h36m3d/simlpe")]
SMALL = [
    "model.simlpe.blocks=2",
    "model.spl.hidden=4",
    "data.batch_size=8",
    "train.max_steps=6",
    "train.lr_milestones=[3]",
    "train.checkpoint_every=2",
    "train.log_every=1",
    "train.device=cpu",
]


def test_every_simlpe_preset_is_there():
    assert {"h36m3d/simlpe", "h36m3d/simlpe-spl", "h36m3d/simlpe-cpu", "h36m3d/simlpe-spl-cpu"} <= set(SIMLPE_PRESETS)


def test_the_recipe_is_spec_8():
    cfg = load_config("h36m3d/simlpe")
    d, t = cfg.data, cfg.train
    assert (d.representation, d.normalization, d.seed_frames, d.target_frames, d.batch_size) == (
        "xyz",
        "none",
        50,
        10,
        256,
    )
    assert (d.windows, d.time_reversal) == ("all", 0.5)
    assert (t.loss, t.lr, t.decay, t.lr_milestones, t.lr_values) == (
        "position_velocity",
        3e-4,
        "piecewise",
        [30000],
        [1e-5],
    )
    assert (t.weight_decay, t.max_steps, t.patience, t.clip) == (1e-4, 40000, 0, 0)
    spl = load_config("h36m3d/simlpe-spl")
    assert (spl.model.head, spl.model.simlpe.head_on) == ("spl", "frames")
    assert spl.data == d and spl.train == cfg.train  # only the model differs
    for name in ("h36m3d/simlpe-cpu", "h36m3d/simlpe-spl-cpu"):
        cpu = load_config(name)
        assert cpu.train.max_steps < t.max_steps and cpu.train.lr_milestones[0] < cpu.train.max_steps


@pytest.mark.parametrize("preset", SIMLPE_PRESETS)
def test_each_preset_trains_a_few_steps_and_scores_in_mm(preset, small_h36m_store, tmp_path):
    from posecast.cli import main

    run = tmp_path / "run"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the small store holds 2 of 15 actions
        code = main(["train", preset, "--data", str(small_h36m_store), "--out", str(run), "--no-progress", *SMALL])
    assert code == 0
    log = [json.loads(line) for line in (run / "log.jsonl").read_text().splitlines()]
    steps = [e for e in log if "loss" in e]
    assert [e["step"] for e in steps] == [1, 2, 3, 4, 5, 6]
    lrs = [e["lr"] for e in steps]
    assert (
        lrs[:3] == [pytest.approx(3e-4)] * 3 and lrs[3:] == [pytest.approx(load_config(preset).train.lr_values[0])] * 3
    )
    result = json.loads((run / "eval" / "h36m-3d-256.json").read_text())
    assert result["unit"] == "mm" and all(v > 0 for v in result["average"]["mpjpe"])
    png = tmp_path / "pred.png"  # render draws a positions model's own joints
    assert (
        main(
            [
                "render",
                "--checkpoint",
                str(run),
                "--protocol",
                "h36m-3d-256",
                "--data",
                str(small_h36m_store),
                "--out",
                str(png),
            ]
        )
        == 0
        and png.stat().st_size > 0
    )


def _small(store, *extra):
    return load_config("h36m3d/simlpe-spl", [f"data.store={store}", *SMALL, *extra])


def _weights(path):
    return torch.load(path, weights_only=True)["model"]


def test_weight_decay_is_adams_l2_term(small_h36m_store, tmp_path):
    trainer, _, _ = build_trainer(_small(small_h36m_store), run_dir=tmp_path / "run", progress=False)
    assert isinstance(trainer.optimizer, torch.optim.Adam) and not isinstance(trainer.optimizer, torch.optim.AdamW)
    assert trainer.optimizer.param_groups[0]["weight_decay"] == 1e-4


def test_time_reversal_reverses_whole_windows(small_h36m_store, tmp_path):
    cfg = _small(small_h36m_store, "data.time_reversal=1.0")
    plain = _small(small_h36m_store, "data.time_reversal=0.0")
    a, _, _ = build_trainer(cfg, run_dir=tmp_path / "a", progress=False)
    b, _, _ = build_trainer(plain, run_dir=tmp_path / "b", progress=False)
    # the same windows in the same order (time_reversal=1 draws one more number a batch, after the windows)
    seed_a, target_a = a.batches.next_batch()
    seed_b, target_b = b.batches.next_batch()
    window_a, window_b = torch.cat([seed_a, target_a], 1), torch.cat([seed_b, target_b], 1)
    torch.testing.assert_close(window_a, window_b.flip(1))


def test_same_seed_same_numbers_and_resume_is_bit_identical(small_h36m_store, tmp_path, monkeypatch):
    cfg = _small(small_h36m_store)
    full, _, _ = build_trainer(cfg, run_dir=tmp_path / "full", progress=False)
    full.fit()
    twin, _, _ = build_trainer(cfg, run_dir=tmp_path / "twin", progress=False)
    twin.fit()
    for key, value in _weights(tmp_path / "full" / "checkpoints" / "last.pt").items():
        torch.testing.assert_close(_weights(tmp_path / "twin" / "checkpoints" / "last.pt")[key], value, rtol=0, atol=0)

    original = Trainer._train_step

    def killed_after_five(self):
        if self.step == 5:
            raise KeyboardInterrupt  # last.pt holds step 4, past the lr milestone, mid-pass of the sampler
        original(self)

    monkeypatch.setattr(Trainer, "_train_step", killed_after_five)
    cut, _, _ = build_trainer(cfg, run_dir=tmp_path / "cut", progress=False)
    with pytest.raises(KeyboardInterrupt):
        cut.fit()
    cut.batches.close()
    monkeypatch.setattr(Trainer, "_train_step", original)
    torch.manual_seed(99)
    again, _, _ = build_trainer(cfg, run_dir=tmp_path / "cut", resume=True, progress=False)
    assert again.resume() == 4
    again.fit()
    full_w, cut_w = (
        _weights(tmp_path / "full" / "checkpoints" / "last.pt"),
        _weights(tmp_path / "cut" / "checkpoints" / "last.pt"),
    )
    for key, value in full_w.items():
        torch.testing.assert_close(cut_w[key], value, rtol=0, atol=0)


def test_cached_xyz_windows_equal_the_converted_ones(small_h36m_store, tmp_path):
    from posecast.training.batches import TrainBatches

    trainer, _, _ = build_trainer(
        _small(small_h36m_store, "data.time_reversal=0.5"), run_dir=tmp_path / "run", progress=False
    )
    cached = trainer.batches
    assert cached._cache is not None  # xyz: cached by default
    fresh = TrainBatches(
        cached.store,
        record_ids=cached.record_ids,
        sampler=type(cached.sampler)(
            [cached.store.poses(int(r)).shape[0] for r in cached.record_ids],
            window=60,
            batch_size=8,
            seed=cached.sampler.seed,
            mode="all",
            time_reversal=0.5,
        ),
        skeleton=cached.skeleton,
        rep="xyz",
        normalizer=cached.normalizer,
        seed_frames=50,
        target_frames=10,
        cache=False,
    )
    for _ in range(3):
        for a, b in zip(cached.next_batch(), fresh.next_batch()):
            torch.testing.assert_close(a, b, rtol=0, atol=1e-6)
