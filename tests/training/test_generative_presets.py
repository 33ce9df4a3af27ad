"""The generative presets (humaneva/, h36m-pos/): the authors' recipes as docs/models/dlow.md and humanmac.md state
them, the parameter counts of their networks, and each DLow stage 2 able to start from its stage 1."""

from __future__ import annotations

import pytest
import torch

from posecast.config import list_presets, load_config, preset_value
from posecast.data.datasets import get_dataset
from posecast.models import build_model, model_entry
from posecast.training.schedules import learning_rate

# the presets of the models trained here (STARS's, humaneva/stars and h36m-pos/stars, describe its imported weights)
GENERATIVE = [
    p
    for p in list_presets()
    if p.split("/")[0] in ("humaneva", "h36m-pos") and model_entry(preset_value(p, "model.backbone")).importer is None
]
#: DLow stage 2 → the stage-1 preset whose run it starts from
STAGES = {p: p.replace("/dlow", "/dlow-vae") for p in GENERATIVE if "/dlow" in p and "/dlow-vae" not in p}


def _model(cfg):
    with torch.device("meta"):  # the architecture only
        return build_model(cfg.model, skeleton=get_dataset(cfg.data.dataset).skeleton, rep=cfg.data.representation)


def test_the_presets_of_both_models_and_their_variants_are_shipped():
    for group, cpu in (("humaneva", True), ("h36m-pos", False)):
        rows = ["dlow-vae", "dlow", "dlow-vae-spl", "dlow-spl", "humanmac", "humanmac-x0", "humanmac-spl"]
        if cpu:
            rows += ["dlow-vae-cpu", "dlow-cpu", "dlow-vae-spl-cpu", "dlow-spl-cpu"]
            rows += ["humanmac-cpu", "humanmac-x0-cpu", "humanmac-spl-cpu"]
        assert {f"{group}/{row}" for row in rows} <= set(GENERATIVE)


@pytest.mark.parametrize("preset", GENERATIVE)
def test_every_generative_preset_trains_the_models_own_objective_on_the_scored_joints(preset):
    cfg = load_config(preset)
    d, t = cfg.data, cfg.train
    assert (d.representation, d.normalization, d.windows, d.time_reversal) == ("xyz", "none", "independent", 0)
    assert (t.loss, t.clip, t.weight_decay, t.patience, t.restore_best) == ("none", 0, 0, 0, False)
    assert (d.seed_frames, d.target_frames) == ((15, 60) if d.dataset == "humaneva" else (25, 100))
    assert _model(cfg).feature_size == (42 if d.dataset == "humaneva" else 48)
    head = cfg.model.head
    assert head == ("spl" if "-spl" in preset else "linear")
    if cfg.model.backbone == "humanmac":
        assert cfg.model.humanmac.target == ("noise" if preset.endswith(("/humanmac", "/humanmac-cpu")) else "x0")
        assert (t.ema, t.ema_start) == (0.995, 2000)
    else:
        assert t.ema == 0 and t.decay == "linear"


@pytest.mark.parametrize(
    ("preset", "epoch_steps", "epochs", "extra"),
    [
        ("humaneva/dlow-vae", 15, 500, {"beta": 0.01}),  # 1,000 windows // 64 an epoch
        ("humaneva/dlow", 31, 500, {"lambda_j": 50.0, "scale": 20.0}),  # 1,000 // 32
        ("h36m-pos/dlow-vae", 78, 500, {"beta": 0.1}),  # 5,000 // 64
        ("h36m-pos/dlow", 31, 500, {"lambda_j": 25.0, "scale": 100.0}),
    ],
)
def test_the_dlow_presets_are_the_authors_recipes(preset, epoch_steps, epochs, extra):
    cfg = load_config(preset)
    t = cfg.train
    stage2 = cfg.model.dlow.stage == "dlow"
    assert (cfg.data.batch_size, t.lr) == ((32, 1e-4) if stage2 else (64, 1e-3))
    assert (t.steps_per_epoch, t.max_steps, t.lr_epochs, t.lr_constant_epochs) == (
        epoch_steps,
        epoch_steps * epochs,
        500,
        100,
    )
    assert {key: getattr(cfg.model.dlow, key) for key in extra} == extra
    rate = lambda step: learning_rate(  # noqa: E731
        step, step // epoch_steps, base=1.0, mode="linear", rate=1, every=1, constant_epochs=100, epochs=500
    )
    assert [rate(epoch_steps * e) for e in (0, 100, 101, 499)] == pytest.approx([1, 1, 1 - 1 / 401, 1 - 399 / 401])


@pytest.mark.parametrize(("preset", "epochs"), [("humaneva/humanmac", 501), ("h36m-pos/humanmac", 1001)])
def test_the_humanmac_presets_are_the_authors_recipes(preset, epochs):
    cfg = load_config(preset)
    t, o = cfg.train, cfg.model.humanmac
    assert (cfg.data.batch_size, t.lr, t.max_steps, t.decay) == (64, 3e-4, 781 * epochs, "piecewise")
    assert t.lr_milestones == [781 * e for e in (75, 150, 225, 275, 350, 450)]
    assert t.lr_values == pytest.approx([3e-4 * 0.9**k for k in range(1, 7)], rel=1e-12)
    assert (o.width, o.ffn, o.heads, o.dropout, o.steps, o.ddim_steps) == (512, 1024, 8, 0.2, 1000, 100)
    pair = (1.0, 0.5) if "humaneva" in preset else (0.8, 1.0)  # (mod_train, mod_test): a setting to sweep on HumanEva-I
    assert (o.mod_train, o.mod_test) == pair
    assert (o.coefficients, o.blocks) == ((10, 4) if "humaneva" in preset else (20, 8))


@pytest.mark.parametrize(
    ("preset", "count"),
    [
        ("humaneva/dlow-vae", 717_174),
        ("h36m-pos/dlow-vae", 725_292),
        ("humaneva/dlow", 7_289_344),  # the mapping, beside the frozen VAE
        ("h36m-pos/dlow", 7_291_648),
        ("humaneva/humanmac", 14_451_754),
        ("h36m-pos/humanmac", 28_401_712),
    ],
)
def test_the_authors_presets_build_the_papers_networks(preset, count):
    model = _model(load_config(preset))
    trained = sum(p.numel() for p in model.parameters() if p.requires_grad)
    assert trained == count


def test_the_cpu_presets_cut_the_budget_and_say_so():
    vae, mapping = load_config("humaneva/dlow-vae-cpu"), load_config("humaneva/dlow-cpu")
    assert vae.train.max_steps == load_config("humaneva/dlow-vae").train.max_steps  # stage 1 as the authors train it
    assert (mapping.data.batch_size, mapping.train.max_steps) == (4, 3000)
    assert mapping.train.lr_constant_epochs / mapping.train.lr_epochs == 0.2  # 20% constant, then linear decay
    mac = load_config("humaneva/humanmac-cpu")
    assert (mac.model.humanmac.width, mac.model.humanmac.ffn, mac.model.humanmac.ddim_steps) == (256, 512, 25)
    full = load_config("humaneva/humanmac").train
    scaled = [round(m / full.max_steps * mac.train.max_steps, -2) for m in full.lr_milestones]
    assert mac.train.lr_milestones == scaled  # the authors' milestones at the same fractions of the schedule
    for spl, plain in (
        ("dlow-vae-spl-cpu", "dlow-vae-cpu"),
        ("dlow-spl-cpu", "dlow-cpu"),
        ("humanmac-spl-cpu", "humanmac-x0-cpu"),
    ):
        a, b = load_config(f"humaneva/{spl}"), load_config(f"humaneva/{plain}")
        assert a.train == b.train and a.data == b.data  # the SPL alone differs: the comparison is not confounded


@pytest.mark.parametrize("stage2", sorted(STAGES))
def test_every_dlow_stage_two_preset_takes_the_vae_of_its_stage_one_preset(stage2):
    second, first = load_config(stage2), load_config(STAGES[stage2])
    assert second.train.init_from == "" and second.model.dlow.stage == "dlow" and first.model.dlow.stage == "vae"
    model, vae = build_model(second.model, skeleton=get_dataset(second.data.dataset).skeleton, rep="xyz"), None
    vae = build_model(first.model, skeleton=get_dataset(first.data.dataset).skeleton, rep="xyz").state_dict()
    model.start_from(vae, source=STAGES[stage2])  # keys and shapes fit: no error
    for key, value in model.vae.state_dict().items():
        assert torch.equal(value, vae[f"vae.{key}"])
