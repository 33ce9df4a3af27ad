"""siMLPe (docs/models/simlpe.md): parameter count, roll-outs, the identity start, and the forward pass against a
reference written here from siMLPe's equations on its own (released) parameter names."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import torch

from posecast.config import load_config
from posecast.errors import InputError
from posecast.models import SiMLPe, SiMLPeConfig, build_model, model_config, parameter_count
from posecast.models.dct import dct_matrix
from posecast.models.simlpe import load_released, released_state_dict


def simlpe(
    *, head="linear", frames=50, blocks=48, out=10, head_on="coefficients", skeleton="h36m", rep="xyz", **sections
) -> SiMLPe:
    torch.manual_seed(0)
    options = {"frames": frames, "blocks": blocks, "out": out, "head_on": head_on}
    cfg = model_config(backbone="simlpe", head=head, simlpe=options, **sections)
    return build_model(cfg, skeleton=skeleton, rep=rep)


def randomize(model: torch.nn.Module, scale: float = 0.1) -> None:
    """Weights far from siMLPe's near-identity start, so that every term of the forward pass shows."""
    torch.manual_seed(1)
    with torch.no_grad():
        for p in model.parameters():
            p.copy_(scale * torch.randn_like(p) + (1.0 if p.dim() == 1 and p.shape[0] == model.feature_size else 0.0))


# --- architecture --------------------------------------------------------------------------------


def test_parameter_count_is_the_released_models():
    cfg = load_config("h36m3d/simlpe")
    with torch.device("meta"):
        model = build_model(cfg.model, skeleton="h36m", rep=cfg.data.representation)
    assert model.feature_size == 66
    assert parameter_count(model) == 137_580  # the authors' count: docs/models/simlpe.md#the-network


def test_dct_is_orthonormal_and_the_dct_ii_formula():
    d = dct_matrix(50)
    torch.testing.assert_close(d @ d.T, torch.eye(50, dtype=torch.float64))
    k, i = 3, 7
    assert math.isclose(float(d[k, i]), math.sqrt(2 / 50) * math.cos(math.pi * (i + 0.5) * k / 50))
    assert math.isclose(float(d[0, 5]), math.sqrt(1 / 50))


def test_starts_as_repeating_the_last_seed_frame():
    model = simlpe().eval()
    seed = torch.randn(3, 50, 66)
    with torch.no_grad():
        pred = model.predict(seed, 25)
    torch.testing.assert_close(pred, seed[:, -1:].expand(-1, 25, -1), atol=1e-5, rtol=0)


def test_predict_is_three_rollouts_of_ten_each_appending_and_dropping_the_oldest():
    model = simlpe(blocks=2).eval()
    randomize(model)
    seed = torch.randn(2, 60, 66)  # more than 50: only the last 50 are read
    with torch.no_grad():
        pred = model.predict(seed, 25)
        window, parts = seed[:, -50:], []
        for _ in range(3):
            parts.append(model._rollout(window))
            window = torch.cat([window[:, 10:], parts[-1]], dim=1)
        manual = torch.cat(parts, dim=1)[:, :25]
        torch.testing.assert_close(pred, manual)
        assert not torch.allclose(pred[:, :10], seed[:, -1:].expand(-1, 10, -1), atol=1e-3)
        torch.testing.assert_close(model.predict(seed[:, -50:], 25), pred)  # older frames are ignored
        torch.testing.assert_close(model.predict(seed, 10), pred[:, :10])


def test_predict_without_autograd_equals_the_training_path():
    """Without autograd, predict runs pieces of windows with the blocks updated in place; every window's
    prediction is the one the autograd path (out-of-place blocks, the whole batch) gives, to float rounding: the
    training path leaves out the FC biases that the norm cancels (here of size 0.1), inference adds them."""
    model = simlpe(blocks=3).eval()
    randomize(model)
    seed = torch.randn(150, 50, 66)  # more than one piece
    with torch.no_grad():
        fast = model.predict(seed, 25)
    with torch.enable_grad():
        reference = model.predict(seed, 25).detach()
    torch.testing.assert_close(fast, reference, rtol=0, atol=3e-5)
    with torch.no_grad():
        torch.testing.assert_close(model.predict(seed[:7], 25), fast[:7], rtol=1e-6, atol=1e-6)


def test_equal_windows_are_predicted_once_and_get_the_prediction_each_gets_alone(monkeypatch):
    """Without autograd each distinct window is run once (equal bits: -0.0 and 0.0 differ) and every copy gets
    the prediction that window gets alone, to the last bit."""
    model = simlpe(blocks=2).eval()
    randomize(model)
    distinct = torch.randn(5, 60, 66)
    distinct[4] = distinct[3]
    distinct[4, -1, 0], distinct[3, -1, 0] = 0.0, -0.0  # differ in the sign of a zero alone
    distinct[2, :10] += 1.0  # frames before the last 50 are not read: the same window as distinct[1] from there
    distinct[2, 10:] = distinct[1, 10:]
    seed = distinct[[0, 1, 3, 0, 4, 2, 1]]
    run = []
    rollouts = model._rollouts
    monkeypatch.setattr(model, "_rollouts", lambda window, n: run.append(len(window)) or rollouts(window, n))
    with torch.no_grad():
        pred = model.predict(seed, 25)
        assert sum(run) == 4  # windows 0, 1 (= 2), 3 and 4
        alone = [model.predict(window[None], 25)[0] for window in seed]
    for k, window in enumerate(alone):
        assert torch.equal(pred[k], window), k
    assert torch.equal(pred[0], pred[3]) and torch.equal(pred[1], pred[6]) and torch.equal(pred[1], pred[5])


def test_forward_trains_on_its_own_rollouts():
    model = simlpe(blocks=2)
    randomize(model)
    seed, target = torch.randn(2, 50, 66), torch.randn(2, 10, 66)
    out = model(seed, target)
    assert out.target is target and out.pred.shape == (2, 10, 66) and model.default_loss == "position_velocity"
    long = model(seed, torch.randn(2, 25, 66))
    with torch.no_grad():
        torch.testing.assert_close(long.pred, model.predict(seed, 25))


def test_any_skeleton_and_joint_count():
    for skeleton, rep, size in (("smpl", "xyz", None), ("h36m", "expmap", 63), ("smpl", "rotmat", 135)):
        model = simlpe(skeleton=skeleton, rep=rep, blocks=3)
        size = size or model.num_joints * 3
        assert model.feature_size == size
        seed = torch.randn(2, 50, size)
        assert model.predict(seed, 12).shape == (2, 12, size)
        expected = 2 * (size * size + size) + 3 * (50 * 50 + 50 + 2 * size)
        assert parameter_count(model) == expected


def test_short_seed_and_bad_config_are_input_errors():
    with pytest.raises(InputError, match="last 50 seed frames"):
        simlpe(blocks=1).predict(torch.zeros(1, 49, 66), 10)
    with pytest.raises(InputError, match="model.simlpe.out=9 frames cannot exceed the model.simlpe.frames=8"):
        SiMLPeConfig(frames=8, out=9)
    with pytest.raises(InputError, match="model.simlpe.head_on='time'; expected one of"):
        model_config(backbone="simlpe", simlpe={"head_on": "time"})


# --- siMLPe-SPL ------------------------------------------------------------------------------------


def test_spl_variant_on_the_decoded_frames_follows_the_position_tree():
    model = simlpe(head="spl", spl={"variant": "sparse", "hidden": 8}, head_on="frames", blocks=2).eval()
    seed = torch.randn(2, 50, 66)
    with torch.no_grad():
        torch.testing.assert_close(model.predict(seed, 10), seed[:, -1:].expand(-1, 10, -1), atol=1e-5, rtol=0)
    from posecast.skeleton import get_skeleton

    parents = get_skeleton("h36m").modelled_parents("xyz")
    assert model.head.inputs == tuple((p,) if p >= 0 else () for p in parents)
    assert sum(p < 0 for p in parents) == 3  # the two hips and the spine start a chain each
    randomize(model, scale=0.3)
    # The head runs per decoded frame: the context of frame t is row t of the IDCT of the stack's output.
    x = torch.randn(1, 50, 66)
    with torch.no_grad():
        offsets = model.predict(x, 10) - x[:, -1:]
        child = next(k for k, p in enumerate(parents) if p >= 0)
        context = torch.randn(4, 66)
        raw = model.head(context)
        moved = model.head(context, joint_inputs=raw + 1.0)  # the child's input changes, its context does not
        assert not torch.allclose(raw[:, 3 * child : 3 * child + 3], moved[:, 3 * child : 3 * child + 3])
    assert torch.isfinite(offsets).all()


# --- the released weights: key mapping and a reference forward pass --------------------------------


def released_like(model: SiMLPe, naming: str = "motion_transformer.transformer") -> dict:
    """A state dict in siMLPe's own names and shapes (norm scales (1, C, 1)) holding ``model``'s weights."""
    ours = model.state_dict()
    state = {
        "motion_fc_in.weight": ours["fc_in.weight"],
        "motion_fc_in.bias": ours["fc_in.bias"],
        "motion_fc_out.weight": ours["head.out.weight"],
        "motion_fc_out.bias": ours["head.out.bias"],
    }
    for i in range(len(model.blocks)):
        state[f"{naming}.{i}.fc0.fc.weight"] = ours[f"blocks.{i}.fc.weight"]
        state[f"{naming}.{i}.fc0.fc.bias"] = ours[f"blocks.{i}.fc.bias"]
        state[f"{naming}.{i}.norm0.alpha"] = ours[f"blocks.{i}.norm.weight"].view(1, -1, 1)
        state[f"{naming}.{i}.norm0.beta"] = ours[f"blocks.{i}.norm.bias"].view(1, -1, 1)
    return {k: v.clone() for k, v in state.items()}


def reference_predict(state: dict, seed: np.ndarray, num_frames: int, *, out: int = 10) -> np.ndarray:
    """siMLPe's test-time roll-outs in float64 NumPy, straight from the released tensors.

    Layout as siMLPe's code: DCT rows (B, S, C), fc_in over C, then (B, C, S) for the blocks with the
    layer norm over axis 1 (the C channels) and alpha/beta of shape (1, C, 1) (no residual around
    the whole stack), back to (B, S, C), fc_out, the inverse DCT (np.linalg.inv), first ``out`` rows,
    plus the last input frame.
    """
    t = {k: v.detach().double().numpy() for k, v in state.items()}
    prefix = (
        "motion_transformer.transformer" if any(k.startswith("motion_transformer") for k in t) else "motion_mlp.mlps"
    )
    blocks = len({k.split(".")[2] for k in t if k.startswith(prefix)})
    frames = t[f"{prefix}.0.fc0.fc.weight"].shape[0]
    dct = np.array(
        [
            [
                (math.sqrt(1 / frames) if k == 0 else math.sqrt(2 / frames))
                * math.cos(math.pi * (i + 0.5) * k / frames)
                for i in range(frames)
            ]
            for k in range(frames)
        ]
    )
    idct = np.linalg.inv(dct)
    window, outs = seed[:, -frames:].astype(np.float64), []
    while sum(o.shape[1] for o in outs) < num_frames:
        x = dct[None] @ window  # (B, S, C)
        x = x @ t["motion_fc_in.weight"].T + t["motion_fc_in.bias"]
        x = x.transpose(0, 2, 1)  # (B, C, S)
        h = x
        for i in range(blocks):
            y = h @ t[f"{prefix}.{i}.fc0.fc.weight"].T + t[f"{prefix}.{i}.fc0.fc.bias"]
            mean = y.mean(axis=1, keepdims=True)
            std = np.sqrt(((y - mean) ** 2).mean(axis=1, keepdims=True) + 1e-5)
            h = h + (y - mean) / std * t[f"{prefix}.{i}.norm0.alpha"] + t[f"{prefix}.{i}.norm0.beta"]
        h = h.transpose(0, 2, 1)  # (B, S, C); no residual around the stack (the released code)
        h = h @ t["motion_fc_out.weight"].T + t["motion_fc_out.bias"]
        pred = (idct[None] @ h)[:, :out] + window[:, -1:]
        outs.append(pred)
        window = np.concatenate([window[:, out:], pred], axis=1)
    return np.concatenate(outs, axis=1)[:, :num_frames]


@pytest.mark.parametrize("naming", ["motion_transformer.transformer", "motion_mlp.mlps"])
def test_released_weights_load_under_either_naming_and_match_the_reference(naming):
    source = simlpe(blocks=4)
    randomize(source)
    state = released_like(source, naming)
    model = simlpe(blocks=4).eval()
    load_released(model, state)
    seed = np.random.default_rng(0).normal(scale=0.3, size=(3, 50, 66))
    with torch.no_grad():
        pred = model.predict(torch.from_numpy(seed).float(), 25).double().numpy()
    expected = reference_predict(state, seed, 25)
    np.testing.assert_allclose(pred, expected, rtol=0, atol=2e-5 * np.abs(expected).max())
    assert np.abs(pred - seed[:, -1:]).max() > 0.1  # the weights do something


def test_released_state_dict_names_the_problem():
    model = simlpe(blocks=2)
    good = released_like(model)
    with pytest.raises(InputError, match="unknown keys"):
        released_state_dict({**good, "decoder.weight": torch.zeros(1)}, source="x.pth")
    with pytest.raises(InputError, match="2 tensors missing"):
        load_released(model, {k: v for k, v in good.items() if "motion_fc_out" not in k}, source="x.pth")
    with pytest.raises(InputError, match="more tensors"):
        load_released(simlpe(blocks=1), good, source="x.pth")
    bad = dict(good)
    bad["motion_fc_in.weight"] = torch.zeros(65, 66)
    with pytest.raises(InputError, match=r"fc_in.weight has shape \(65, 66\)"):
        load_released(model, bad, source="x.pth")
    with pytest.raises(InputError, match="not a siMLPe state dict"):
        released_state_dict({"motion_fc_in.weight": "text"}, source="x.pth")


# --- posecast import simlpe -----------------------------------------------------------------------

RELEASED = Path(__file__).resolve().parents[3] / "shared" / "checkpoints" / "simlpe" / "h36m_model_40000.pth"


def _saved_released(tmp_path) -> Path:
    """A full-size siMLPe state dict in the released naming (random weights), as a .pth file."""
    model = simlpe()
    randomize(model, scale=0.01)
    path = tmp_path / "released.pth"
    torch.save(released_like(model), path)
    return path


def test_import_writes_a_run_that_forecaster_load_reads(tmp_path):
    from posecast.api import import_model
    from posecast.forecaster import Forecaster

    src = _saved_released(tmp_path)
    best = import_model("simlpe", src, out=tmp_path / "run")
    assert best == tmp_path / "run" / "checkpoints" / "best.pt" and (tmp_path / "run" / "config.yaml").is_file()
    forecaster = Forecaster.load(tmp_path / "run")
    assert forecaster.rep == "xyz" and forecaster.meta["preset"] == "simlpe-released"  # its label in reports
    assert forecaster.normalizer.mode == "none"
    assert load_config(tmp_path / "run" / "config.yaml").model.backbone == "simlpe"
    state = torch.load(src, weights_only=True)
    seed = np.random.default_rng(1).normal(scale=0.3, size=(2, 50, 66))
    with torch.no_grad():
        pred = forecaster.model.predict(torch.from_numpy(seed).float(), 25).double().numpy()
    expected = reference_predict(state, seed, 25)
    np.testing.assert_allclose(pred, expected, rtol=0, atol=2e-5 * np.abs(expected).max())
    with pytest.raises(InputError, match="already holds a run"):
        import_model("simlpe", src, out=tmp_path / "run")


def _write(kind: str, tmp_path) -> Path:
    path = tmp_path / f"{kind}.pth"
    good = _saved_released(tmp_path)
    if kind == "missing":
        return tmp_path / "nothing.pth"
    if kind == "folder":
        path.mkdir()
    elif kind == "empty":
        path.write_bytes(b"")
    elif kind == "truncated":
        path.write_bytes(good.read_bytes()[: good.stat().st_size // 2])
    elif kind == "garbage":
        path.write_bytes(b"\x00\x01 this is not a torch file " * 50)
    elif kind == "tensor":
        torch.save(torch.zeros(3), path)
    elif kind == "wrong_keys":
        torch.save({"encoder.weight": torch.zeros(2, 2)}, path)
    elif kind == "wrong_shapes":
        state = torch.load(good, weights_only=True)
        state["motion_transformer.transformer.3.fc0.fc.weight"] = torch.zeros(40, 40)
        torch.save(state, path)
    elif kind == "too_few_blocks":
        state = torch.load(good, weights_only=True)
        torch.save({k: v for k, v in state.items() if ".47." not in k}, path)
    elif kind == "npz":
        with open(path, "wb") as f:  # an .npz under the .pth name
            np.savez(f, weight=np.zeros(3))
    elif kind == "nan_weights":
        state = torch.load(good, weights_only=True)
        state["motion_transformer.transformer.3.fc0.fc.weight"][0, 0] = float("nan")
        torch.save(state, path)
    elif kind == "posecast_checkpoint":
        torch.save({"format": "posecast-checkpoint-1", "model": {}, "forecaster": {}}, path)
    return path


BAD_FILES = {
    "missing": "no such",
    "folder": "a folder",
    "empty": "empty file",
    "truncated": "damaged",
    "garbage": "siMLPe state dict",
    "tensor": "holds a Tensor",
    "wrong_keys": "unknown keys",
    "wrong_shapes": r"blocks\.3\.fc\.weight has shape \(40, 40\)",
    "too_few_blocks": "tensors missing",
    "posecast_checkpoint": "not a siMLPe state dict",
    "npz": "an .npz archive of numpy arrays, not a torch file",
    "nan_weights": r"blocks\.3\.fc\.weight holds NaN or infinite weights",
}


@pytest.mark.parametrize(("kind", "message"), BAD_FILES.items())
def test_bad_import_file_is_one_line_naming_it(kind, message, tmp_path, capsys):
    from posecast.api import import_model
    from posecast.cli import main

    path = _write(kind, tmp_path)
    with pytest.raises(InputError, match=message) as err:
        import_model("simlpe", path, out=tmp_path / "run")
    assert str(path) in str(err.value) and "\n" not in str(err.value)
    assert not (tmp_path / "run").exists()  # nothing written for a bad file
    assert main(["import", "simlpe", str(path), "--out", str(tmp_path / "run2")]) == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and str(path) in lines[0]


def test_import_never_replaces_a_users_files_in_a_folder_that_is_not_a_run(tmp_path, capsys):
    from posecast.cli import main

    src = _saved_released(tmp_path)
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "config.yaml").write_text("my own config\n")
    assert main(["import", "simlpe", str(src), "--out", str(mine)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "not empty and not a run folder" in err[0] and str(mine) in err[0], err
    assert sorted(p.name for p in mine.iterdir()) == ["config.yaml"]
    assert (mine / "config.yaml").read_text() == "my own config\n"


def test_import_removes_what_a_killed_import_left_and_a_full_disk_leaves_nothing(tmp_path, monkeypatch, capsys):
    import errno
    import os

    from posecast.cli import main

    src = _saved_released(tmp_path)
    run = tmp_path / "run"
    (run / "checkpoints").mkdir(parents=True)
    (run / "checkpoints" / ".best.pt.x1y2z3.tmp").write_bytes(b"half a checkpoint")  # a kill mid-write

    def full(fd):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(os, "fsync", full)
    assert main(["import", "simlpe", str(src), "--out", str(run)]) == 2
    monkeypatch.undo()
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "No space left on device" in err[0], err
    assert list((run / "checkpoints").iterdir()) == [] and list(run.iterdir()) == [run / "checkpoints"]  # no half run
    assert main(["import", "simlpe", str(src), "--out", str(run)]) == 0
    assert sorted(p.name for p in (run / "checkpoints").iterdir()) == ["best.pt"]


@pytest.mark.skipif(not RELEASED.is_file(), reason="../shared/checkpoints/simlpe/h36m_model_40000.pth is not here")
def test_the_released_checkpoint_imports_and_matches_the_reference(tmp_path):
    from posecast.api import import_model
    from posecast.forecaster import Forecaster

    import_model("simlpe", RELEASED, out=tmp_path / "run")
    forecaster = Forecaster.load(tmp_path / "run")
    assert parameter_count(forecaster.model) == 137_580
    state = torch.load(RELEASED, map_location="cpu", weights_only=True)
    assert len(state) == 196 and any(k.startswith("motion_transformer.transformer.47.") for k in state)
    seed = np.random.default_rng(2).normal(scale=0.2, size=(4, 50, 66))
    seed = np.cumsum(seed * 0.01, axis=1) + np.random.default_rng(3).normal(scale=0.3, size=(4, 1, 66))  # smooth
    with torch.no_grad():
        pred = forecaster.model.predict(torch.from_numpy(seed).float(), 25).double().numpy()
    expected = reference_predict(state, seed, 25)
    np.testing.assert_allclose(pred, expected, rtol=0, atol=1e-5)  # 1e-5 m = 0.01 mm
    assert np.abs(pred - seed[:, -1:]).max() > 1e-3  # the trained weights move the pose


@pytest.mark.skipif(not RELEASED.is_file(), reason="../shared/checkpoints/simlpe/h36m_model_40000.pth is not here")
def test_the_imported_model_gives_simlpes_own_numbers_on_walking(h36m_dir, tmp_path):
    """posecast evaluate of the imported weights = siMLPe's test (benchmarks/simlpe_reference_eval.py,
    written without posecast's code) to 0.05 mm at every target frame; walking of subject 5."""
    import importlib.util
    import warnings

    from posecast.api import evaluate, import_model

    spec = importlib.util.spec_from_file_location(
        "simlpe_ref", Path(__file__).resolve().parents[2] / "benchmarks" / "simlpe_reference_eval.py"
    )
    ref = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(ref)
    raw = tmp_path / "raw" / "S5"
    raw.mkdir(parents=True)
    for sub in (1, 2):
        for suffix in (".npz", ".txt"):
            if (h36m_dir / "S5" / f"walking_{sub}{suffix}").is_file():
                (raw / f"walking_{sub}{suffix}").symlink_to(h36m_dir / "S5" / f"walking_{sub}{suffix}")
    import_model("simlpe", RELEASED, out=tmp_path / "run")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the other 14 actions are missing on purpose
        ours = evaluate(tmp_path / "run", protocol="h36m-3d-256", data=raw.parent)
    theirs = ref.evaluate(raw.parent, RELEASED)["walking"]
    got = ours["actions"]["walking"]["mpjpe"]
    for ms, frame in ref.HORIZONS.items():
        assert abs(got[frame] - theirs[ms]) < 0.05, (ms, got[frame], theirs[ms])
    # and the published order of magnitude (siMLPe's paper, walking: 9.9 mm at 80 ms)
    assert 9.0 < got[1] < 10.5 and 50.0 < got[24] < 62.0


# --- the training path: the block stack as one autograd node (models/simlpe_stack.py) -------------


def _plain_blocks(h, blocks):
    """The blocks as autograd sees them one by one (Block.forward): the reference of the stack."""
    for block in blocks:
        h = block(h)
    return h


def test_block_stack_gradients_pass_gradcheck(monkeypatch):
    from posecast.models import simlpe_stack
    from posecast.models.simlpe import Block

    torch.manual_seed(0)
    blocks = torch.nn.ModuleList(Block(6, 4) for _ in range(3)).double()
    weights = [(torch.randn_like(p)).requires_grad_() for p in blocks.parameters()]
    h = torch.randn(6, 5, 4, dtype=torch.float64, requires_grad=True)
    # 5 windows in pieces of 2, 2 and 1
    assert torch.autograd.gradcheck(lambda h, *w: simlpe_stack._BlockStack.apply(h, 2, 1e-5, *w), (h, *weights))
    monkeypatch.setattr(simlpe_stack, "TRAINING_PIECE", 2)
    torch.testing.assert_close(simlpe_stack.block_stack(h, blocks), _plain_blocks(h, blocks))


def _with_stack(monkeypatch, stack):
    from posecast.models import simlpe as module

    monkeypatch.setattr(module, "block_stack", stack)


def test_block_stack_equals_autograd_of_the_blocks(monkeypatch):
    """Outputs equal, and every gradient equals autograd's block by block to float rounding."""
    from posecast.models.simlpe_stack import block_stack

    model = simlpe(blocks=6)
    randomize(model)
    seed, target = torch.randn(150, 50, 66), torch.randn(150, 10, 66)  # three pieces of windows, one short

    def run(stack):
        _with_stack(monkeypatch, stack)
        model.zero_grad()
        out = model(seed, target)
        (out.pred - out.target).square().mean().backward()
        return out.pred.detach(), {n: p.grad.clone() for n, p in model.named_parameters()}

    pred, grads = run(block_stack)
    reference, expected = run(_plain_blocks)
    torch.testing.assert_close(pred, reference)
    scale = max(g.abs().max() for g in expected.values())
    for name, grad in grads.items():  # relative to the largest gradient: the fc biases' are 0 but for rounding
        torch.testing.assert_close(grad / scale, expected[name] / scale, rtol=0, atol=1e-5, msg=name)


def test_training_losses_equal_those_of_the_autograd_blocks(monkeypatch):
    """Six Adam steps of siMLPe's objective give the losses of the block-by-block autograd path (the
    old code, written above) to float tolerance."""
    from posecast.models.simlpe_stack import block_stack
    from posecast.training.losses import position_velocity_loss

    gen = torch.Generator().manual_seed(3)
    walk = torch.cumsum(0.01 * torch.randn(96, 60, 66, generator=gen), dim=1)  # smooth trajectories
    batches = [walk[i : i + 32] for i in range(0, 96, 32)] * 2

    def losses(stack):
        _with_stack(monkeypatch, stack)
        model = simlpe(blocks=8)
        randomize(model, scale=0.05)  # blocks far from the identity start, so that each one shows
        optimizer = torch.optim.Adam(model.parameters(), lr=3e-4, weight_decay=1e-4)
        out = []
        for batch in batches:
            loss = position_velocity_loss(model(batch[:, :50], batch[:, 50:]).pred, batch[:, 50:], joint_size=3)
            optimizer.zero_grad()
            loss.backward()
            optimizer.step()
            out.append(loss.item())
        return torch.tensor(out)

    reference = losses(_plain_blocks)
    torch.testing.assert_close(losses(block_stack), reference, rtol=1e-5, atol=0)
    assert (reference[3:] < reference[:3]).all()  # the second pass over the same batches: the steps train
