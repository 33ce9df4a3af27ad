import dataclasses
import re

import pytest
import torch

from posecast.config import apply_overrides, config_from_dict, list_presets, load_config, preset_path
from posecast.data.datasets import get_dataset
from posecast.errors import InputError
from posecast.evaluation import get_protocol
from posecast.models import build_model
from posecast.skeleton import get_skeleton

PRESETS = list_presets()


def test_every_paper_row_has_a_preset_for_both_datasets():
    rows = [
        "rnn",
        "rnn-spl",
        "rnn-mean",
        "rnn-per-joint",
        "rnn-spl-indep",
        "rnn-spl-random",
        "rnn-spl-reverse",
        "seq2seq",
        "seq2seq-spl",
        "seq2seq-sampling",
        "seq2seq-sampling-spl",
        "seq2seq-dropout",
        "seq2seq-dropout-spl",
        "quaternet",
        "quaternet-spl",
        "zero-velocity",
    ]
    for dataset in ("amass", "h36m"):
        assert {f"{dataset}/{row}" for row in rows} <= set(PRESETS)
    assert {"synthetic/rnn-spl", "synthetic/rnn"} <= set(PRESETS)


@pytest.mark.parametrize("name", PRESETS)
def test_preset_loads_and_builds_its_model(name):
    cfg = load_config(name)
    assert cfg.name == name
    skeleton = get_skeleton(get_dataset(cfg.data.dataset).skeleton or "smpl")  # a BVH store's own: SMPL here
    with torch.device("meta"):  # the architecture only, no memory
        model = build_model(cfg.model, skeleton=skeleton, rep=cfg.data.representation)
    assert (
        model.feature_size
        == model.num_joints * {"rotmat": 9, "quat": 4, "expmap": 3, "xyz": 3}[cfg.data.representation]
    )
    assert model.num_joints == len(skeleton.modelled_joints(cfg.data.representation))
    if cfg.eval.has_protocol:  # "none": the stochastic presets, validated without a protocol for now
        assert get_protocol(cfg.eval.protocol).accepts_skeleton(skeleton.name) or cfg.data.dataset == "synthetic"
    else:
        assert cfg.data.representation == "xyz"


@pytest.mark.parametrize(
    "name, fields",
    [
        (
            "h36m/rnn-spl",
            dict(
                cell="gru", head="spl", spl_variant="sparse", spl_hidden=64, rep="rotmat", loss="joint_wise", rate=0.98
            ),
        ),
        (
            "amass/rnn-spl",
            dict(
                cell="lstm", head="spl", spl_variant="dense", spl_hidden=64, rep="rotmat", loss="joint_wise", rate=0.98
            ),
        ),
        (
            "amass/seq2seq-sampling-spl",
            dict(cell="lstm", spl_variant="dense", rep="expmap", loss="joint_wise", rate=0.95),
        ),
        ("h36m/seq2seq-spl", dict(cell="gru", spl_variant="sparse", spl_hidden=64, rep="expmap", rate=0.95)),
        ("amass/quaternet-spl", dict(cell="gru", spl_variant="sparse", spl_hidden=128, rep="quat", loss="euler")),
        ("h36m/quaternet-spl", dict(cell="gru", spl_variant="sparse", spl_hidden=128, rep="quat", loss="euler")),
        ("amass/rnn", dict(head="dense", loss="mse")),
        ("amass/rnn-mean", dict(head="dense", loss="mse")),
        ("amass/rnn-per-joint", dict(head="dense", loss="joint_wise")),
    ],
)
def test_table4_and_spec6_settings(name, fields):
    cfg = load_config(name)
    m, d, t = cfg.model, cfg.data, cfg.train
    got = dict(
        cell=getattr(m.options, "cell", None),
        head=m.head,
        spl_variant=m.spl.variant,
        spl_hidden=m.spl.hidden,
        rep=d.representation,
        loss=t.loss,
        rate=t.decay_rate,
    )
    assert {k: got[k] for k in fields} == fields


def test_quaternet_training_settings():
    cfg = load_config("amass/quaternet")
    assert (cfg.data.normalization, cfg.train.decay, cfg.train.decay_rate, cfg.train.clip) == (
        "none",
        "epoch",
        0.96,
        0.1,
    )
    assert cfg.model.quaternet.teacher_forcing_decay == 0.98


# Training sequences of each dataset's split (docs/datasets.md): SPL's AMASS list; H3.6M subjects 1, 6, 7, 8, 9, 11
# × 15 actions × 2 subactions. With the trainer's epoch (one window a sequence) they fix the epoch length.
TRAIN_SEQUENCES = {"amass": 7865, "h36m": 180}


@pytest.mark.parametrize("name", [p for p in PRESETS if p.split("/")[0] in TRAIN_SEQUENCES])
def test_schedules_still_train_at_the_first_validation(name):
    """Per-epoch decays tuned for AMASS's 123-step epoch must not vanish in H3.6M's 3-step one."""
    from posecast.training.sampler import WindowSampler
    from posecast.training.schedules import learning_rate

    cfg = load_config(name)
    t, window = cfg.train, cfg.data.seed_frames + cfg.data.target_frames
    sampler = WindowSampler(
        [window] * TRAIN_SEQUENCES[cfg.data.dataset], window=window, batch_size=cfg.data.batch_size, seed=0
    )
    step = t.validate_every
    epoch = step // sampler.steps_per_epoch()
    lr = learning_rate(step, epoch, base=t.lr, mode=t.decay, rate=t.decay_rate, every=t.decay_every)
    assert lr >= 0.5 * t.lr, f"{name}: lr {lr:.3g} at step {step}"
    if cfg.model.backbone == "quaternet":
        ratio = cfg.model.quaternet.teacher_forcing_ratio * cfg.model.quaternet.teacher_forcing_decay**epoch
        assert ratio >= 0.1, f"{name}: teacher-forcing ratio {ratio:.3g} at step {step}"


def test_window_sizes_per_dataset():
    assert (load_config("amass/rnn").data.seed_frames, load_config("amass/rnn").data.target_frames) == (120, 24)
    assert (load_config("h36m/rnn").data.seed_frames, load_config("h36m/rnn").data.target_frames) == (50, 25)


def test_ablations_change_only_the_spl_tree_or_variant():
    base = load_config("h36m/rnn-spl").model
    reverse = dataclasses.replace(base, spl=dataclasses.replace(base.spl, tree="reverse"))
    assert load_config("h36m/rnn-spl-reverse").model == reverse
    indep = dataclasses.replace(base, spl=dataclasses.replace(base.spl, variant="indep"))
    assert load_config("h36m/rnn-spl-indep").model == indep
    assert load_config("h36m/rnn-spl-random").model.spl.tree == "random"


def test_override_changes_the_value():
    cfg = load_config("amass/rnn-spl", ["train.lr=5e-4", "model.rnn.hidden=512", "data.windows=uniform"])
    assert (cfg.train.lr, cfg.model.rnn.hidden, cfg.data.windows) == (5e-4, 512, "uniform")


@pytest.mark.parametrize(
    "override, message",
    [
        ("train.lrr=1", "unknown key 'train.lrr'"),
        ("nosection.x=1", "unknown key 'nosection'"),
        ("train.lr=fast", "'train.lr'"),
        ("model.rnn.hidden=1.5", "'model.rnn.hidden'"),
        ("model.hidden=512", "unknown key 'model.hidden'; model options live beside their model: model.rnn.hidden,"),
        (
            "model.spl_hidden=4",
            "unknown key 'model.spl_hidden'; model options live beside their model: model.spl.hidden",
        ),
        ("model.rnn.cell=rnn", "bad value for 'model.rnn.cell': Invalid value 'rnn', expected one of [lstm, gru]"),
        ("model.head=mlp", "bad value for 'model.head': Invalid value 'mlp', expected one of [dense, linear, spl]"),
        ("data.representation=euler", "'data.representation': Invalid value 'euler', expected one of [rotmat,"),
        ("data.windows=sometimes", "'data.windows': Invalid value 'sometimes', expected one of [per-sequence,"),
        ("train.decay=cosine", "'train.decay': Invalid value 'cosine', expected one of ["),
        ("train.loss=l7", "'train.loss': Invalid value 'l7', expected one of [auto,"),
        ("train.device=tpu", "'train.device': Invalid value 'tpu', expected one of [auto, cpu, cuda]"),
        ("data.normalization=minmax", "'data.normalization': Invalid value 'minmax', expected one of ["),
        ("model.rnn.hidden=0", "model.rnn.hidden must be positive, got 0"),
        ("train.lr=nan", "train.lr must be a finite number"),
        ("eval.protocol=missing", "eval.protocol='missing'; expected one of ['amass-spl'"),
        ("train.lr", "expected key=value"),
    ],
)
def test_bad_overrides_raise_input_error_naming_the_key(override, message):
    with pytest.raises(InputError, match=re.escape(message)):
        load_config("amass/rnn-spl", [override])


def test_unknown_preset_and_bad_yaml(tmp_path):
    with pytest.raises(InputError, match="unknown preset 'amass/nope'"):
        load_config("amass/nope")
    bad = tmp_path / "bad.yaml"
    bad.write_text("train:\n  lr: [1, 2\n")
    with pytest.raises(InputError, match="bad.yaml"):
        load_config(bad)
    typo = tmp_path / "typo.yaml"
    typo.write_text("train:\n  learning_rate: 0.1\n")
    with pytest.raises(InputError, match="train.learning_rate"):
        load_config(typo)


def test_yaml_file_with_a_base_preset(tmp_path):
    path = tmp_path / "mine.yaml"
    path.write_text("base: h36m/rnn-spl\ntrain:\n  lr: 2.0e-4\n")
    cfg = load_config(path)
    assert cfg.name == "mine" and cfg.train.lr == 2e-4 and cfg.model.rnn.cell == "gru"


def test_dict_and_yaml_round_trip(tmp_path):
    cfg = load_config("amass/quaternet-spl", ["train.seed=5"])
    assert config_from_dict(cfg.to_dict()) == cfg
    path = tmp_path / "config.yaml"
    path.write_text(cfg.to_yaml())
    assert load_config(path) == cfg
    assert apply_overrides(cfg, ["train.max_steps=7"]).train.max_steps == 7
    assert preset_path("amass/rnn").name == "rnn.yaml"


@pytest.mark.parametrize(
    "overrides, message",
    [
        (["train.lr_milestones=[]", "train.lr_values=[]"], "needs train.lr_milestones"),
        (["train.lr_milestones=[10, 5]", "train.lr_values=[1e-4, 1e-5]"], "increasing order"),
        (["train.lr_milestones=[10]", "train.lr_values=[]"], "same length"),
        (["train.lr_milestones=[10]", "train.lr_values=[-1.0]"], "positive learning rates"),
        (["train.weight_decay=-1e-4"], "weight_decay"),
        (["data.time_reversal=1.5"], "time_reversal"),
        (["data.windows=every"], "data.windows"),
        (["model.simlpe.frames=0"], "model.simlpe.frames"),
    ],
)
def test_simlpe_recipe_fields_are_validated(overrides, message):
    with pytest.raises(InputError, match=message):
        load_config("h36m3d/simlpe", overrides)
