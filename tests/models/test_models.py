"""Every registered backbone × head: shapes, gradients, teacher forcing, and predict ≡ forward on own outputs."""

from __future__ import annotations

import copy
import dataclasses
import pickle

import pytest
import torch
from omegaconf import OmegaConf

from posecast.errors import InputError
from posecast.models import (
    ModelConfig,
    ModelOutput,
    MotionModel,
    build_model,
    list_models,
    model_config,
    model_config_class,
    model_entry,
    register_model,
)
from posecast.models.base import RecurrentConfig
from posecast.models.config import from_flat
from posecast.models.heads import DenseConfig, LinearHead, head_entry, list_heads, register_head, unregister_head
from posecast.models.heads.registry import SECTION_RESERVED, out_size
from posecast.models.options import Options, positive
from posecast.models.quaternet import QuaterNetConfig
from posecast.models.registry import baseline_model, list_baselines, options_section, unregister_model
from posecast.models.rnn import RNNConfig
from posecast.models.seq2seq import Seq2seqConfig
from posecast.skeleton import REPRESENTATIONS, SKELETON_NAMES, get_skeleton


def trained_here(name: str) -> bool:
    """False for a network posecast only imports: its ``check_config`` refuses every configuration (STARS)."""
    try:
        entry = model_entry(name)
        entry.cls.check_config(entry.options() if entry.options else None, seed_frames=50)
    except InputError:
        return False
    return True


# The backbones posecast trains × every head they support: the training pass's tests (an imported-only network
# has its own).
CASES = [
    (name, head)
    for name in list_models()
    if trained_here(name)
    for head in list_heads()
    if model_entry(name).supports_head(head)
]
# Deterministic backbones: ``predict`` is ``forward`` fed its own outputs (a generative model's forward is its loss)
DETERMINISTIC = [(name, head) for name, head in CASES if not model_entry(name).cls.stochastic]
# The recurrent backbones (options extending RecurrentConfig): a one-frame seed, a residual of the input.
RECURRENT = [name for name in list_models() if issubclass(model_entry(name).options or object, RecurrentConfig)]
# Small sizes of the registered sections, each entry's own (``tiny=`` of its registration; none: its defaults).
TINY = {
    **{name: dict(model_entry(name).tiny) for name in list_models() if model_entry(name).tiny},
    **{name: dict(head_entry(name).tiny) for name in list_heads() if head_entry(name).tiny},
}


def rep_of(backbone: str) -> str:
    """The representation each backbone is tested with: seq2seq on exp-maps, else the first it supports."""
    supported = model_entry(backbone).representations
    return "expmap" if backbone == "seq2seq" else ("rotmat" if "rotmat" in supported else supported[0])


def tiny(backbone: str, head: str = "spl", **sections: dict) -> ModelConfig:
    """A small config: ``tiny("rnn", rnn={"cell": "gru"})`` changes fields of one section."""
    return model_config(
        backbone=backbone, head=head, **{n: {**TINY.get(n, {}), **sections.get(n, {})} for n in {*TINY, *sections}}
    )


def build(backbone: str, head: str = "spl", *, skeleton: str = "smpl", **overrides) -> MotionModel:
    torch.manual_seed(0)
    return build_model(tiny(backbone, head, **overrides), skeleton=skeleton, rep=rep_of(backbone))


def inputs(model: MotionModel, *, seed_frames: int = 4, target_frames: int = 3, batch: int = 2):
    shape = (batch, seed_frames + target_frames, model.num_joints, model.joint_size)
    frames = torch.randn(shape)
    if model.rep == "quat":
        frames = frames / frames.norm(dim=-1, keepdim=True)
    frames = frames.flatten(-2)
    return frames[:, :seed_frames], frames[:, seed_frames:]


def test_every_backbone_is_registered():
    assert set(list_models()) >= {"zero_velocity", "constant_velocity", "rnn", "seq2seq", "quaternet", "simlpe"}
    assert set(list_heads()) >= {"dense", "linear", "spl"} and RECURRENT == ["quaternet", "rnn", "seq2seq"]


@pytest.mark.parametrize(("name", "head"), CASES)
def test_output_shapes_and_finite(name, head):
    model = build(name, head)
    seed, target = inputs(model)
    out = model(seed, target)
    assert isinstance(out, ModelOutput)
    assert out.pred.shape == out.target.shape
    assert out.pred.shape[-1] == model.feature_size
    assert out.extra_loss.shape == ()
    assert torch.isfinite(out.pred).all() and torch.isfinite(out.extra_loss)
    pred = model.predict(seed, 5)
    assert pred.shape == (2, 5, model.feature_size) and torch.isfinite(pred).all()


@pytest.mark.parametrize(("name", "head"), CASES)
def test_gradient_reaches_every_parameter(name, head):
    model = build(name, head)
    if not model.is_trainable:
        assert not list(model.parameters())
        return
    with torch.no_grad():  # a zero-initialised layer (HumanMAC's outputs) passes no gradient before a first step
        for p in model.parameters():
            p.add_(0.01 * torch.randn_like(p))
    seed, target = inputs(model)
    out = model(seed, target)
    ((out.pred - out.target).square().mean() + out.extra_loss).backward()
    trained = [(n, p) for n, p in model.named_parameters() if p.requires_grad]  # frozen ones are not trained
    inert = model.inert_parameters()
    missing = [n for n, p in trained if n not in inert and (p.grad is None or not p.grad.abs().sum() > 0)]
    assert not missing, f"{name}/{head}: no gradient for {missing}"
    assert all(p.grad is None or not p.grad.any() for n, p in trained if n in inert)  # their exact gradient


@pytest.mark.parametrize(("name", "head"), CASES)
def test_inert_parameters_change_no_output(name, head):
    """What ``inert_parameters`` names moves neither ``forward`` nor ``predict`` (beyond float rounding)."""
    model = build(name, head).eval()
    inert = model.inert_parameters()
    assert inert <= dict(model.named_parameters()).keys()
    if not inert:
        return
    seed, target = inputs(model)
    with torch.no_grad():
        before = model(seed, target).pred, model.predict(seed, 4)
        for n, p in model.named_parameters():
            if n in inert:
                p.add_(torch.randn_like(p))
        after = model(seed, target).pred, model.predict(seed, 4)
    for a, b in zip(before, after):
        torch.testing.assert_close(a, b, rtol=1e-5, atol=1e-5)


@pytest.mark.parametrize(("name", "head"), DETERMINISTIC)
def test_predict_equals_forward_fed_its_own_outputs(name, head):
    model = build(name, head).eval()
    seed, _ = inputs(model)
    with torch.no_grad():
        pred = model.predict(seed, 4)
        out = model(seed, pred)
    # RNN: frame Ts − 1 onwards of the all-frames output predicts the target frames.
    torch.testing.assert_close(out.pred[:, -4:], pred)
    torch.testing.assert_close(out.target[:, -4:], pred)


@pytest.mark.parametrize(("name", "head"), CASES)
def test_sample_follows_the_stochastic_contract(name, head):
    """``sample``: K futures (B, K, T, N) drawn from the generator alone for a stochastic model; a deterministic
    one returns its one prediction (K = 1). Either way the same generator state gives the same futures."""
    model = build(name, head).eval()
    seed, _ = inputs(model)

    def draw(state: int) -> torch.Tensor:
        return model.sample(seed, 3, 4, generator=torch.Generator().manual_seed(state))

    first = draw(0)
    torch.testing.assert_close(draw(0), first, rtol=0, atol=0)
    if model.stochastic:
        assert first.shape == (2, 4, 3, model.feature_size) and not torch.allclose(draw(1), first)
    else:
        assert first.shape == (2, 1, 3, model.feature_size)
        with torch.no_grad():
            torch.testing.assert_close(first, model.predict(seed, 3).unsqueeze(1))


@pytest.mark.parametrize("name", RECURRENT)
def test_prediction_is_a_residual_of_the_input(name):
    model = build(name, "linear").eval()
    with torch.no_grad():
        model.head.out.weight.zero_()
        model.head.out.bias.zero_()
        if model.rep == "quat":  # QuaterNet multiplies: its residual is the identity rotation
            model.head.out.bias.view(-1, 4)[:, 0] = 1.0  # identity quaternion ⊗ q = q
    seed, _ = inputs(model)
    with torch.no_grad():
        pred = model.predict(seed, 3)
    torch.testing.assert_close(pred, seed[:, -1:].expand(-1, 3, -1))


def test_zero_velocity_repeats_the_last_seed_frame():
    model = build("zero_velocity")
    seed, target = inputs(model)
    out = model(seed, target)
    torch.testing.assert_close(out.pred, seed[:, -1:].expand_as(target))
    assert out.target is target and not model.is_trainable


def test_rnn_compares_every_next_frame():
    model = build("rnn", rnn={"cell": "gru"})
    seed, target = inputs(model)
    out = model(seed, target)
    torch.testing.assert_close(out.target, torch.cat([seed, target], 1)[:, 1:])
    assert model.default_loss == "joint_wise" and build("rnn", "dense").default_loss == "mse"


def test_seq2seq_variants_feed_truth_or_own_predictions():
    seed, target = inputs(build("seq2seq"))
    other = target + 1.0
    for variant, reads_truth in (("supervised", True), ("dropout", True), ("sampling", False)):
        model = build("seq2seq", seq2seq={"variant": variant}).eval()
        with torch.no_grad():
            a, b = model(seed, target).pred, model(seed, other).pred
        torch.testing.assert_close(a[:, 0], b[:, 0])  # the first step reads the last seed frame
        assert (not torch.allclose(a[:, 1:], b[:, 1:])) == reads_truth, variant
        if not reads_truth:
            torch.testing.assert_close(a, model.predict(seed, target.shape[1]))
    assert build("seq2seq", seq2seq={"variant": "dropout"}).input_dropout.p == 0.1
    assert build("seq2seq", seq2seq={"variant": "supervised"}).input_dropout.p == 0.0


def test_seq2seq_shares_one_cell():
    model = build("seq2seq")
    cells = [m for m in model.modules() if isinstance(m, torch.nn.RNNBase)]
    assert len(cells) == 1


def test_quaternet_teacher_forcing_ratio_decays_and_is_saved():
    model = build("quaternet", quaternet={"teacher_forcing_decay": 0.5})
    assert model.teacher_forcing_ratio == 1.0
    model.on_epoch_end()
    model.on_epoch_end()
    assert model.teacher_forcing_ratio == 0.25
    fresh = build("quaternet")
    fresh.load_state_dict(model.state_dict())
    assert fresh.teacher_forcing_ratio == 0.25


def test_quaternet_without_teacher_forcing_trains_on_its_own_predictions():
    model = build("quaternet", quaternet={"teacher_forcing_ratio": 0.0}).train()
    seed, target = inputs(model)
    out = model(seed, target)
    torch.testing.assert_close(out.pred, model.predict(seed, target.shape[1]))
    quats = out.pred.view(*out.pred.shape[:-1], -1, 4)
    torch.testing.assert_close(quats.norm(dim=-1), torch.ones(quats.shape[:-1]))


def test_quaternet_penalty_is_on_the_raw_output():
    model = build("quaternet", "linear", quaternet={"norm_penalty": 0.01}).eval()
    with torch.no_grad():
        model.head.out.weight.zero_()
        model.head.out.bias.fill_(1.0)  # every raw quaternion (1, 1, 1, 1): ‖out‖² = 4
    seed, target = inputs(model)
    out = model(seed, target)
    torch.testing.assert_close(out.extra_loss, torch.tensor(0.01 * 9.0))


def test_quaternet_with_an_lstm_cell():
    model = build("quaternet", quaternet={"cell": "lstm"})
    seed, target = inputs(model)
    assert torch.isfinite(model(seed, target).pred).all()


def test_quaternet_needs_quaternions():
    with pytest.raises(
        InputError, match=r"model 'quaternet' supports the representations \['quat'\], not rep='rotmat'"
    ):
        build_model(tiny("quaternet"), skeleton="smpl", rep="rotmat")


@pytest.mark.parametrize("name", RECURRENT)
def test_h36m_skeleton_and_every_representation(name):
    for rep in set(model_entry(name).representations) - {"xyz"}:
        torch.manual_seed(0)
        model = build_model(tiny(name, spl={"variant": "sparse"}, **{name: {"cell": "gru"}}), skeleton="h36m", rep=rep)
        seed, target = inputs(model, seed_frames=2, target_frames=2, batch=1)
        assert model(seed, target).pred.shape[-1] == 21 * {"rotmat": 9, "quat": 4, "expmap": 3}[rep]


@pytest.mark.parametrize("name", RECURRENT)
def test_one_frame_seed(name):
    model = build(name)
    seed, target = inputs(model, seed_frames=1)
    assert model.predict(seed, 2).shape == (2, 2, model.feature_size)
    assert torch.isfinite(model(seed, target).pred).all()


def test_wrong_feature_size_is_an_input_error():
    model = build("rnn")
    with pytest.raises(InputError, match=r"\(B, T, 135\)"):
        model.predict(torch.zeros(2, 3, 134), 2)


# --- registry and config -----------------------------------------------------------------------


def test_register_model_refuses_a_duplicate():
    with pytest.raises(ValueError, match="already registered"):

        @register_model("rnn")
        class Again(MotionModel):
            pass


def test_unknown_model_and_unknown_key_are_input_errors():
    with pytest.raises(InputError, match="model.backbone='lstm3'; expected one of \\['constant_velocity'"):
        build_model({"backbone": "lstm3"}, skeleton="smpl", rep="rotmat")
    with pytest.raises(InputError, match="unknown keys"):
        build_model({"backbone": "rnn", "units": 3}, skeleton="smpl", rep="rotmat")
    with pytest.raises(InputError, match="model.rnn"):
        model_config(rnn={"units": 3})


def test_config_validates_its_choices_and_ranges():
    with pytest.raises(InputError, match=r"model.spl.variant='full'; expected one of \['sparse', 'dense', 'indep'\]"):
        model_config(spl={"variant": "full"})
    with pytest.raises(InputError, match=r"model.rnn.cell='rnn'; expected one of \['lstm', 'gru'\]"):
        RNNConfig(cell="rnn")
    with pytest.raises(InputError, match=r"model.rnn.hidden must be positive, got 0"):
        RNNConfig(hidden=0)
    with pytest.raises(InputError, match="model.quaternet.norm_penalty must be a finite number"):
        QuaterNetConfig(norm_penalty=float("nan"))
    with pytest.raises(dataclasses.FrozenInstanceError):
        RNNConfig().hidden = 3  # type: ignore[misc]
    assert (
        RNNConfig(cell="gru").cell == "gru" and type(RNNConfig(cell="gru").cell) is str
    )  # checkpoints pickle plain str


def test_build_from_an_omegaconf_structured_config():
    schema = OmegaConf.structured(model_config_class())
    cfg = OmegaConf.merge(schema, OmegaConf.from_dotlist(["rnn.hidden=8", "spl.hidden=4"]))
    model = build_model(cfg, skeleton="smpl", rep="rotmat")
    assert model.cell.hidden_size == 8 and model.head.hidden == 4
    assert build_model(OmegaConf.to_object(cfg), skeleton="smpl", rep="rotmat").cell.hidden_size == 8


def test_a_section_of_an_unselected_model_is_harmless():
    cfg = model_config(backbone="zero_velocity", rnn={"hidden": 3}, spl={"hidden": 2})
    assert cfg.options is None and not build_model(cfg, skeleton="smpl", rep="rotmat").is_trainable


@pytest.mark.parametrize("name", list_models())
def test_a_model_refuses_the_representations_it_does_not_support(name):
    entry = model_entry(name)
    for rep in REPRESENTATIONS:
        if rep in entry.representations:
            assert build_model(tiny(name), skeleton="h36m", rep=rep).rep == rep
        else:
            with pytest.raises(InputError, match=rf"model '{name}' supports .*{entry.representations[0]}.*rep='{rep}'"):
                build_model(tiny(name), skeleton="h36m", rep=rep)


@pytest.mark.parametrize("name", list_models())
def test_baselines_are_the_parameter_free_registrations(name):
    entry = model_entry(name)
    trainable = build_model(tiny(name), skeleton="smpl", rep=rep_of(name)).is_trainable
    assert entry.baseline == (not trainable)
    assert (entry.baseline_name in list_baselines()) == entry.baseline
    if entry.baseline:
        assert baseline_model(entry.baseline_name) == name


def test_baselines_include_the_command_line_names():
    assert {"zero-velocity", "constant-velocity"} <= set(list_baselines())
    with pytest.raises(InputError, match="unknown baseline 'rnn'"):
        baseline_model("rnn")


# The flat layout of earlier posecast versions (one ModelConfig for every backbone), as checkpoints and run configs
# stored it (hand-written).
FLAT = {
    "backbone": "seq2seq",
    "cell": "gru",
    "hidden": 12,
    "num_layers": 1,
    "embed": 256,
    "input_dropout": 0.2,
    "head": "dense",
    "head_hidden": 7,
    "spl_variant": "sparse",
    "spl_tree": "random",
    "spl_tree_seed": 3,
    "spl_hidden": 5,
    "seq2seq_variant": "dropout",
    "teacher_forcing_ratio": 1.0,
    "teacher_forcing_decay": 0.98,
    "norm_penalty": 0.01,
    "simlpe_frames": 50,
    "simlpe_blocks": 48,
    "simlpe_out": 10,
    "simlpe_head_on": "coefficients",
}


def test_a_flat_config_of_earlier_versions_maps_onto_the_sections():
    nested = from_flat(FLAT)
    assert nested["seq2seq"] == {
        "cell": "gru",
        "hidden": 12,
        "num_layers": 1,
        "input_dropout": 0.2,
        "variant": "dropout",
    }
    assert nested["dense"] == {"hidden": 7} and "spl" not in nested and "rnn" not in nested  # unselected: defaults
    cfg = model_config(FLAT)
    assert (cfg.backbone, cfg.head, cfg.options, cfg.head_options) == (
        "seq2seq",
        "dense",
        Seq2seqConfig(cell="gru", hidden=12, variant="dropout", input_dropout=0.2),
        DenseConfig(hidden=7),
    )
    with pytest.raises(InputError, match=r"unknown keys \['units'\]"):
        from_flat({**FLAT, "units": 3})


def test_a_registered_head_is_built_from_its_section():
    @dataclasses.dataclass(frozen=True)
    class ScaledConfig:
        scale: float = 2.0

    @register_head("scaled", options=ScaledConfig)
    def scaled(options, *, context_size, skeleton, rep):
        return LinearHead(context_size, out_size(skeleton, rep))

    try:
        cfg = model_config(backbone="rnn", head="scaled", rnn=TINY["rnn"], scaled={"scale": 3.0})
        assert cfg.head_options == ScaledConfig(3.0)
        assert isinstance(build_model(cfg, skeleton="smpl", rep="rotmat").head, LinearHead)
        with pytest.raises(ValueError, match="already registered"):
            register_head("scaled")(scaled)
    finally:
        unregister_head("scaled")
    assert "scaled" not in list_heads()


def test_a_model_config_pickles_and_copies():
    """The schema class is built at run time; DDP's spawned workers and deepcopy rebuild it from the registries."""
    cfg = tiny("rnn", "dense", rnn={"cell": "gru"})
    assert pickle.loads(pickle.dumps(cfg)) == cfg and copy.deepcopy(cfg) == cfg


POSITION_BACKBONES = [n for n in list_models() if "xyz" in model_entry(n).representations and trained_here(n)]


@pytest.mark.parametrize("skeleton", SKELETON_NAMES)
@pytest.mark.parametrize("name", POSITION_BACKBONES)
@pytest.mark.parametrize("head", list_heads())
def test_positions_models_predict_the_position_joints(name, head, skeleton):
    skel = get_skeleton(skeleton)
    cfg = model_config(backbone=name, head=head, **TINY)
    torch.manual_seed(0)
    model = build_model(cfg, skeleton=skel, rep="xyz")
    assert model.num_joints == len(skel.position_joints) and model.feature_size == 3 * len(skel.position_joints)
    seed, target = torch.randn(2, 4, model.feature_size), torch.randn(2, 3, model.feature_size)
    out = model(seed, target)
    assert out.pred.shape == out.target.shape and torch.isfinite(out.pred).all()
    assert model.predict(seed, 5).shape == (2, 5, model.feature_size)


def test_registration_leaves_the_model_and_its_options_as_written():
    """The registered name lives on the entry: neither the class nor its options class gains an attribute."""

    @dataclasses.dataclass(frozen=True)
    class PlainConfig(Options):
        hidden: int = positive(3)

    class Plain(MotionModel):
        pass

    before = (dict(vars(Plain)), dict(vars(PlainConfig)))
    register_model("plain", options=PlainConfig)(Plain)
    try:
        assert (dict(vars(Plain)), dict(vars(PlainConfig))) == before
        assert model_entry("plain").cls is Plain and options_section(PlainConfig) == "model.plain"
        with pytest.raises(InputError, match=r"model.plain.hidden must be positive"):  # the entry names the key
            PlainConfig(hidden=0)
    finally:
        unregister_model("plain")
    assert options_section(PlainConfig) is None


@pytest.mark.parametrize("name", list_models())
def test_a_model_is_built_with_the_heads_its_entry_lists_and_refuses_others(name):
    entry = model_entry(name)
    refused = [head for head in list_heads() if not entry.supports_head(head)]
    for head in refused:
        with pytest.raises(InputError, match=rf"model '{name}' takes the heads \[.*\], not head='{head}'"):
            build(name, head)

    @register_head("elsewhere")
    def elsewhere(options, *, context_size, skeleton, rep):
        return LinearHead(context_size, out_size(skeleton, rep))

    try:  # a head registered after the model: a model that lists its heads refuses it
        if entry.heads is not None:
            with pytest.raises(InputError, match="not head='elsewhere'"):
                build(name, "elsewhere")
        else:
            assert isinstance(build(name, "elsewhere"), MotionModel)
    finally:
        unregister_head("elsewhere")


def test_a_section_name_is_an_identifier_and_not_one_of_the_config_s_own():
    public = {name for name in dir(ModelConfig) if not name.startswith("_")}
    assert public <= SECTION_RESERVED  # a model or head of such a name would hide ModelConfig's attribute
    for bad in ("head", "options", "to_dict", "two words", "_private"):
        with pytest.raises(ValueError, match="cannot name the config section"):
            register_model(bad)(MotionModel)
    with pytest.raises(ValueError, match="a head's"):
        register_model("spl")(MotionModel)


def _with_torch_dropout(model: MotionModel) -> MotionModel:
    """A copy of ``model`` whose dropout layers are torch's ``nn.Dropout`` (the reference of posecast's)."""
    model = copy.deepcopy(model)
    for module in list(model.modules()):
        for name, child in list(module.named_children()):
            if isinstance(child, torch.nn.Dropout):
                setattr(module, name, torch.nn.Dropout(child.p))
    return model


@pytest.mark.parametrize(("name", "head"), CASES)
def test_dropout_draws_torchs_masks(name, head):
    """Every dropout layer is posecast's (models/dropout.py), and a training pass gives torch's ``nn.Dropout``'s
    loss and gradients to the last bit, leaving the generator where torch's leaves it."""
    from posecast.models.dropout import Dropout

    model = build(name, head)
    assert not any(type(m) is torch.nn.Dropout for m in model.modules()), "use posecast.models.dropout.Dropout"
    if not any(isinstance(m, Dropout) and m.p > 0 for m in model.modules()):
        return  # no dropout at this size: nothing drawn
    seed, target = inputs(model)

    def step(m):
        torch.manual_seed(1)
        out = m(seed, target)
        loss = (out.pred - out.target).square().mean() + out.extra_loss
        loss.backward()
        return loss.detach(), {n: p.grad for n, p in m.named_parameters() if p.grad is not None}, torch.rand(3)

    loss, grads, after = step(model)
    expected_loss, expected_grads, expected_after = step(_with_torch_dropout(model))
    assert torch.equal(loss, expected_loss) and torch.equal(after, expected_after)
    assert grads.keys() == expected_grads.keys()
    assert all(torch.equal(grads[n], expected_grads[n]) for n in grads), name
