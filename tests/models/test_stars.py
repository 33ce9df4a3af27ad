"""STARS: the network against a forward pass written out from its equations, the skeleton mask against the
listed edges, the restricted weight loader, the sampling contract, and the released weights."""

from __future__ import annotations

import collections
import math
import os
import pickle
import re
from pathlib import Path

import numpy as np
import pytest
import torch
import torch.nn.functional as F
from torch.testing import assert_close

from posecast.errors import InputError
from posecast.models import build_model, model_config, parameter_count
from posecast.models.stars import (
    STARS_SAMPLES,
    STARSConfig,
    load_released,
    read_released,
    released_config,
    skeleton_mask,
)
from posecast.skeleton import get_skeleton

RELEASED = Path(__file__).resolve().parents[3] / "shared" / "checkpoints" / "stars"
TINY = {"dct_n": 3, "t_his": 4, "t_pred": 5, "channels": [4, 3, 4, 3, 6, 3, 4], "latent_hidden": 2}

#: the off-diagonal edges of S over the V kept joints (0-based), as docs/models/stars.md lists them
EDGES = {
    "humaneva15": [(0, 1), (0, 4), (0, 13), (1, 2), (1, 4), (2, 3), (2, 5), (3, 6), (4, 5), (5, 6), (7, 8), (7, 10),
                   (8, 9), (8, 11), (9, 12), (10, 11), (11, 12)],
    "h36m17": [(0, 1), (0, 3), (1, 2), (1, 4), (2, 5), (3, 4), (4, 5), (6, 7), (7, 8), (8, 9), (10, 11), (10, 13),
               (11, 12), (11, 14), (12, 15), (13, 14), (14, 15)],
}  # fmt: skip


def listed_mask(skeleton: str) -> torch.Tensor:
    v = len(get_skeleton(skeleton).position_joints)
    mask = torch.eye(v, dtype=torch.float64)
    for i, j in EDGES[skeleton]:
        mask[i, j] = mask[j, i] = 1.0
    return mask


def stars(skeleton: str = "humaneva15", **options):
    torch.manual_seed(0)
    return build_model(model_config(backbone="stars", stars=options), skeleton=skeleton, rep="xyz")


def randomise_statistics(model):
    """Batch-norm statistics and PReLU slopes away from their defaults, so that the reference must apply them."""
    generator = torch.Generator().manual_seed(1)
    with torch.no_grad():
        for module in model.modules():
            if isinstance(module, torch.nn.BatchNorm2d):
                module.running_mean.copy_(torch.randn(module.running_mean.shape, generator=generator))
                module.running_var.copy_(torch.rand(module.running_var.shape, generator=generator) + 0.5)
                module.weight.copy_(torch.randn(module.weight.shape, generator=generator))
                module.bias.copy_(torch.randn(module.bias.shape, generator=generator))
            if isinstance(module, torch.nn.PReLU):
                module.weight.copy_(torch.rand(1, generator=generator) * 0.5)
    return model


@pytest.mark.parametrize("skeleton", EDGES)
def test_the_skeleton_mask_is_the_listed_edges(skeleton):
    assert_close(skeleton_mask(get_skeleton(skeleton)).double(), listed_mask(skeleton))


# --------------------------------------------------------------------------- the network written out


def spec_forward(state: dict, seed: torch.Tensor, eps: torch.Tensor, *, n: int, t_his: int, t_pred: int, mask):
    """docs/models/stars.md step by step, float64: seed (B, t_his, 3V), ε (50B, C, n, V) → (B, 50, t_pred, 3V)."""
    batch, _, size = seed.shape
    v, frames = size // 3, t_his + t_pred
    k, i = torch.arange(frames, dtype=torch.float64)[:, None], torch.arange(frames, dtype=torch.float64)[None]
    dct = torch.where(k == 0, math.sqrt(1 / frames), math.sqrt(2 / frames)) * torch.cos(
        math.pi * (i + 0.5) * k / frames
    )
    padded = torch.cat([seed, seed[:, -1:].expand(-1, t_pred, -1)], dim=1)  # the last observed pose repeated
    coordinate_major = padded.reshape(batch, frames, v, 3).transpose(2, 3).reshape(batch, frames, 3 * v)
    res = torch.einsum("kl,bld->bkd", dct[:n], coordinate_major).reshape(batch, n, 3, v).permute(0, 2, 1, 3)

    def bn(x, prefix):
        mean, var = state[f"{prefix}.running_mean"], state[f"{prefix}.running_var"]
        scale = state[f"{prefix}.weight"] / torch.sqrt(var + 1e-5)
        return (x - mean[:, None, None]) * scale[:, None, None] + state[f"{prefix}.bias"][:, None, None]

    def block(prefix, x, masked):
        s = {key[len(prefix) + 1 :]: value for key, value in state.items() if key.startswith(prefix + ".")}
        if "residual.0.weight" in s:
            r = torch.einsum("oi,bitv->botv", s["residual.0.weight"][:, :, 0, 0], x)
            r = bn(r + s["residual.0.bias"][:, None, None], f"{prefix}.residual.1")
        else:
            r = x
        y = torch.einsum("bctv,vtq->bcqv", x, s["gcn.T"])
        y = torch.einsum("bctv,tvw->bctw", y, s["gcn.A"] * mask if masked else s["gcn.A"])
        y = F.pad(y, (0, 0, 1, 1))  # the (3, 1) kernel over the coefficients, padding 1
        w = s["tcn.0.weight"]
        y = sum(torch.einsum("oi,bitv->botv", w[:, :, d, 0], y[:, :, d : d + n]) for d in range(3))
        out = bn(y + s["tcn.0.bias"][:, None, None], f"{prefix}.tcn.1") + r
        return torch.where(out >= 0, out, s["prelu.weight"] * out)

    def linear(x, prefix):
        return x @ state[f"{prefix}.weight"].T + state[f"{prefix}.bias"]

    h = res
    for b, masked in enumerate((False, True, True)):
        h = block(f"st_gcnns.{b}", h, masked)
    eps = eps.reshape(STARS_SAMPLES, batch, *eps.shape[1:])
    level1 = {}
    for a in range(5):
        for b in range(10):
            m = 10 * a + b
            u = block("st_gcnns.3", h + state["T1"][a] + state["A1"][b], False)
            mu = linear(block("e_mu_1", u, False).mean(dim=(2, 3)), "e_mu_2")[..., None, None]
            logvar = linear(block("e_logvar_1", u, False).mean(dim=(2, 3)), "e_logvar_2")[..., None, None]
            z = mu + eps[m] * torch.exp(logvar / 2)
            level1[m] = block("st_gcnns.4", torch.cat([u, z], dim=1), True)
    futures = []
    for m2 in range(STARS_SAMPLES):
        b, a = divmod(m2, 5)  # m2 = 5b + a
        x = level1[10 * a + b] + state["T2"][b] + state["A2"][a]
        for blk, masked in ((5, False), (6, True), (7, False)):
            x = block(f"st_gcnns.{blk}", x, masked)
        x = (x + res).permute(0, 2, 1, 3).reshape(batch, n, 3 * v)
        out = torch.einsum("ln,bnd->bld", torch.linalg.inv(dct)[:, :n], x)  # (B, L, 3V) coordinate-major
        futures.append(out.reshape(batch, frames, 3, v).transpose(2, 3).reshape(batch, frames, 3 * v)[:, t_his:])
    return torch.stack(futures, dim=1)


def test_the_network_is_its_equations_written_out():
    model = randomise_statistics(stars(**TINY)).double().eval()
    state = model.state_dict()
    seed = torch.randn(2, 6, model.feature_size, dtype=torch.float64, generator=torch.Generator().manual_seed(2))
    with torch.no_grad():
        got = model.sample(seed, 5, STARS_SAMPLES, generator=torch.Generator().manual_seed(3))
    eps = torch.randn(STARS_SAMPLES * 2, 3, 3, 14, dtype=torch.float64, generator=torch.Generator().manual_seed(3))
    expected = spec_forward(state, seed[:, -4:], eps, n=3, t_his=4, t_pred=5, mask=listed_mask("humaneva15"))
    assert got.shape == (2, STARS_SAMPLES, 5, 42)
    assert_close(got, expected)
    assert (expected[:, 1:] - expected[:, :1]).abs().amax() > 1e-3  # the anchors make the futures differ
    zero = spec_forward(state, seed[:, -4:], eps * 0, n=3, t_his=4, t_pred=5, mask=listed_mask("humaneva15"))
    assert (zero - expected).abs().amax() > 1e-3  # ε matters in this configuration
    dense = spec_forward(state, seed[:, -4:], eps, n=3, t_his=4, t_pred=5, mask=torch.ones(14, 14, dtype=torch.float64))
    assert (dense - expected).abs().amax() > 1e-3  # and so does the mask
    with torch.no_grad():
        assert_close(model.predict(seed, 5), zero[:, 0])  # the first future with ε = 0
        assert_close(model.predict(seed, 3), zero[:, 0, :3])


# --------------------------------------------------------------------------- the sampling contract


def test_a_generator_state_fixes_the_futures_and_k_is_a_prefix():
    model = stars(**TINY).eval()
    seed = torch.randn(3, 4, model.feature_size)
    with torch.no_grad():
        first = model.sample(seed, 5, 50, generator=torch.Generator().manual_seed(7))
        again = model.sample(seed, 5, 50, generator=torch.Generator().manual_seed(7))
        other = model.sample(seed, 5, 50, generator=torch.Generator().manual_seed(8))
        few = model.sample(seed, 2, 7, generator=torch.Generator().manual_seed(7))
    assert_close(first, again, rtol=0, atol=0)
    assert not torch.allclose(first, other)
    assert_close(few, first[:, :7, :2])  # the first K of the 50, in STARS's order, the same noise
    with torch.no_grad():  # one window alone gets its own futures (rows do not mix)
        alone = model.sample(seed[1:2], 5, 50, generator=torch.Generator().manual_seed(7))
    assert alone.shape == (1, 50, 5, model.feature_size)


@pytest.mark.parametrize(
    ("call", "problem"),
    [
        (lambda m, s: m.sample(s, 6, 50), r"predicts 1\.\.5 frames"),
        (lambda m, s: m.sample(s, 5, 51), r"draws 1\.\.50 futures"),
        (lambda m, s: m.sample(s, 5, 0), r"draws 1\.\.50 futures"),
        (lambda m, s: m.predict(s[:, :3], 5), "reads the last 4 seed frames, got a seed of 3"),
        (lambda m, s: m.predict(s[..., :-1], 5), r"\(B, T, 42\)"),
        (lambda m, s: m(s, s), "posecast does not implement STARS's training objective"),
    ],
)
def test_what_stars_cannot_do_is_an_input_error(call, problem):
    model = stars(**TINY)
    with pytest.raises(InputError, match=problem):
        call(model, torch.zeros(2, 4, model.feature_size))


def test_training_stars_is_refused_before_anything_runs():
    with pytest.raises(InputError, match="`posecast import stars` loads its released weights"):
        type(stars(**TINY)).check_config(STARSConfig(), seed_frames=15)


def test_joints_must_match_the_skeleton_and_the_channels_are_seven():
    with pytest.raises(InputError, match=r"model.stars.joints=16, but skeleton 'humaneva15' has 14 position joints"):
        stars(joints=16)
    with pytest.raises(InputError, match="model.stars.channels must be 7 positive widths"):
        STARSConfig(channels=(128, 64))
    with pytest.raises(InputError, match="model.stars.dct_n=80 exceeds the 75 frames"):
        STARSConfig(dct_n=80)


@pytest.mark.parametrize(
    ("skeleton", "options", "count"), [("humaneva15", {}, 303_100), ("h36m17", {"dct_n": 20}, 409_884)]
)
def test_the_shared_adjacencies_leave_the_released_parameter_counts(skeleton, options, count):
    model = stars(skeleton, **options)
    assert parameter_count(model) == count  # docs/models/stars.md; the files hold 4,704 / 15,360 more (copies)
    assert model.st_gcnns[4].gcn.A is model.st_gcnns[2].gcn.A is model.st_gcnns[6].gcn.A
    assert model.st_gcnns[5].gcn.A is model.st_gcnns[3].gcn.A


# --------------------------------------------------------------------------- the released files


class RunsCode:
    def __init__(self, marker):
        self.marker = marker

    def __reduce__(self):
        return os.system, (f"touch {self.marker}",)


def test_a_weights_file_that_would_run_code_is_refused_and_nothing_runs(tmp_path):
    marker, path = tmp_path / "ran", tmp_path / "evil.p"
    path.write_bytes(pickle.dumps({"model_dict": RunsCode(marker), "meta": {}}))
    with pytest.raises(
        InputError, match=r"evil.p: refused to load: the pickle names (posix|os|nt)\.system, not a tensor"
    ):
        read_released(path)
    assert not marker.exists()
    path.write_bytes(pickle.dumps({"meta": {}}))
    with pytest.raises(InputError, match="evil.p: not a released STARS file"):
        read_released(path)
    path.write_bytes(b"\x80\x04garbage")
    with pytest.raises(InputError, match="evil.p: cannot read pickle"):
        read_released(path)


def released(name: str) -> Path:
    path = RELEASED / name
    if not path.is_file():
        pytest.skip(f"{path} is not here")
    return path


@pytest.mark.parametrize(
    ("name", "skeleton", "n", "t_his", "t_pred"),
    [("humaneva_0500.p", "humaneva15", 8, 15, 60), ("h36m_0500.p", "h36m17", 20, 25, 100)],
)
def test_the_released_weights_load_and_draw_50_futures(name, skeleton, n, t_his, t_pred):
    state = read_released(released(name))
    assert len(state) == 171
    found = released_config(state)
    assert found.skeleton == skeleton and (found.options.dct_n, found.options.t_his, found.options.t_pred) == (
        n,
        t_his,
        t_pred,
    )
    model = build_model(model_config(backbone="stars", stars=vars(found.options)), skeleton=skeleton, rep="xyz")
    load_released(model, state)
    model.eval()
    seed = torch.randn(2, t_his, model.feature_size, generator=torch.Generator().manual_seed(0)) * 0.2
    with torch.no_grad():
        futures = model.sample(seed, t_pred, 50, generator=torch.Generator().manual_seed(1))
    assert futures.shape == (2, 50, t_pred, model.feature_size) and torch.isfinite(futures).all()
    tampered = dict(state, **{"st_gcnns.6.gcn.A": state["st_gcnns.6.gcn.A"] + 1e-3})
    with pytest.raises(InputError, match="st_gcnns.6.gcn.A differs from st_gcnns.2.gcn.A"):
        load_released(model, tampered)
    with pytest.raises(InputError, match=r"e_mu_2.weight has shape \(64, 31\)"):
        load_released(model, dict(state, **{"e_mu_2.weight": torch.zeros(64, 31)}))
    with pytest.raises(InputError, match="1 tensors missing"):
        load_released(model, {k: v for k, v in state.items() if k != "T1"})


def test_released_humaneva_weights_on_test_windows_keep_their_errors(datasets_dir, tmp_path):
    """Windows 0, 4, 64, 141, 187 of the HumanEva-I test set: best-of-50 ADE, FDE (m, the flattened 14-joint
    pose) and APD, as this network gives them; it equals STARS's own code to 3e-7 m on all 188 windows and
    reproduces the published averages (docs/models/stars.md)."""
    from posecast.data.prepare import prepare
    from posecast.data.store import MotionStore
    from posecast.data.windows import dlow_windows

    raw = datasets_dir / "humaneva15" / "data_3d_humaneva15.npz"
    if not raw.is_file():
        pytest.skip(f"{raw} is not here")
    state = read_released(released("humaneva_0500.p"))
    model = build_model(
        model_config(backbone="stars", stars=vars(released_config(state).options)), skeleton="humaneva15", rep="xyz"
    )
    load_released(model, state)
    prepare("humaneva", raw=raw, out=tmp_path / "store", progress=False)
    store = MotionStore.open(tmp_path / "store")
    records = store.sequences("test")
    ids, starts = dlow_windows([r.length for r in records], history=15, future=60)
    pick = [0, 4, 64, 141, 187]
    windows = store.gather([records[ids[i]].id for i in pick], starts[pick], 75).astype(np.float64)
    windows = (windows[:, :, 1:] - windows[:, :, :1]).reshape(len(pick), 75, 42)  # root-relative, root dropped
    with torch.no_grad():
        seed = torch.from_numpy(windows[:, :15]).float()
        futures = model.eval().sample(seed, 60, 50, generator=torch.Generator().manual_seed(1)).double().numpy()
    error = np.linalg.norm(futures - windows[:, None, 15:], axis=-1)  # (5, 50, 60)
    flat = futures.reshape(len(pick), 50, -1)
    apd = np.sqrt(((flat[:, :, None] - flat[:, None]) ** 2).sum(-1)).sum((1, 2)) / (50 * 49)
    assert_close(error.mean(-1).min(1), np.array([0.254767, 0.104643, 0.424799, 0.455107, 0.264108]), atol=2e-6, rtol=0)
    assert_close(error[..., -1].min(1), np.array([0.3748, 0.141899, 0.465647, 0.335826, 0.355088]), atol=2e-6, rtol=0)
    assert_close(apd, np.array([6.97179, 6.28804, 5.15377, 7.36988, 5.48826]), atol=2e-5, rtol=0)


# --------------------------------------------------------------------------- evaluation's fused path, the import


def test_the_fused_evaluation_path_is_the_modules_numbers():
    """In evaluation mode the network runs channels last with the batch norms folded in; the modules' layout (the
    released code's) gives the same futures to float32 rounding, with ε and with z = μ."""
    model = randomise_statistics(stars(**TINY)).eval()
    seed = torch.randn(3, TINY["t_his"], model.feature_size, generator=torch.Generator().manual_seed(2))
    eps = torch.randn(150, TINY["channels"][3], TINY["dct_n"], model.num_joints, generator=torch.Generator())
    with torch.no_grad():
        for noise in (eps, None):
            assert_close(model._futures(seed, noise), model._module_futures(seed, noise), atol=1e-5, rtol=1e-5)


def _import(path, out: Path, capsys) -> Path:
    from posecast.cli import main

    assert main(["import", "stars", str(path), "--out", str(out)]) == 0
    assert f"wrote {out / 'checkpoints' / 'best.pt'}" in capsys.readouterr().out
    return out


def test_import_then_evaluate_reproduces_stars_own_numbers_under_both_rules(humaneva_store, tmp_path, capsys):
    """`posecast import stars humaneva_0500.p`, then `posecast evaluate` on humaneva-dlow: STARS's own test code's
    numbers (docs/models/stars.md#expected-numbers) to ±0.0005, both averaging rules (50 futures of 188 windows:
    about 13 s of CPU on one thread)."""
    import json

    from posecast.cli import main

    run = _import(released("humaneva_0500.p"), tmp_path / "stars", capsys)
    assert (run / "config.yaml").read_text().startswith("name: humaneva/stars")
    out = tmp_path / "stars.json"
    assert (
        main(["evaluate", str(run), "--protocol", "humaneva-dlow", "--data", str(humaneva_store), "--json", str(out)])
        == 0
    )
    result = json.loads(out.read_text())
    expected = {  # APD, ADE, FDE, MMADE, MMFDE of STARS's diverse/main.py, seeds 1–3 agreeing within 1e-5
        "skip-singletons": (6.0323, 0.2166, 0.2415, 0.3283, 0.3207),
        "all": (6.0409, 0.2180, 0.2431, 0.3268, 0.3202),
    }
    for rule, numbers in expected.items():
        got = [result["rules"][rule][key] for key in ("apd", "ade", "fde", "mmade", "mmfde")]
        assert_close(
            torch.tensor(got, dtype=torch.float64), torch.tensor(numbers, dtype=torch.float64), atol=5e-4, rtol=0
        )
    assert result["samples"] == 50 and result["sampling_seed"] == 0
    assert (run / "eval" / "humaneva-dlow.json").is_file()
    capsys.readouterr()
    assert main(["report", str(run)]) == 0
    published = r"STARS \(published: Xu, Wang & Gui, ECCV 2022\) +skip-singletons +183 +50 +6\.0310 +0\.2170"
    assert re.search(published, capsys.readouterr().out)


def test_the_h36m_weights_import_and_run_on_h36m_dlow(small_h36m_positions_store, tmp_path, capsys):
    import json
    import warnings

    from posecast.cli import main

    run = _import(released("h36m_0500.p"), tmp_path / "stars-h36m", capsys)
    assert (run / "config.yaml").read_text().startswith("name: h36m-pos/stars")
    out = tmp_path / "h36m.json"
    argv = ["evaluate", str(run), "--protocol", "h36m-dlow", "--data", str(small_h36m_positions_store)]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # a small file: not the benchmark's 5,168 windows
        assert main([*argv, "--samples", "10", "--json", str(out)]) == 0
    result = json.loads(out.read_text())
    assert result["samples"] == 10 and result["n_samples"] == 9 and result["rules"]["all"]["apd"] > 0
    assert not (run / "eval" / "h36m-dlow.json").exists()  # another K than the protocol's: not the run's result


@pytest.mark.parametrize(
    ("kind", "problem"),
    [
        ("code", "refused to load: the pickle names"),
        ("torch-file", "cannot read pickle"),
        ("no-model-dict", "not a released STARS file"),
        ("other-sizes", "match no released STARS network"),
        ("missing-tensor", "tensors missing"),
    ],
)
def test_a_bad_stars_file_is_one_line_naming_it_and_nothing_runs(kind, problem, tmp_path, capsys):
    from posecast.cli import main

    marker, path = tmp_path / "ran", tmp_path / "weights.p"
    if kind == "code":
        path.write_bytes(pickle.dumps({"model_dict": RunsCode(marker), "meta": {}}))
    elif kind == "torch-file":
        torch.save({"model_dict": {}}, path)
    elif kind == "no-model-dict":
        path.write_bytes(pickle.dumps({"meta": {}}))
    else:
        state = read_released(released("humaneva_0500.p"))
        if kind == "other-sizes":
            state["T1"] = torch.zeros(5, 1, 128, 9, 1)
        else:
            del state["st_gcnns.7.prelu.weight"]
        path.write_bytes(pickle.dumps({"model_dict": collections.OrderedDict(state), "meta": {}}))
    assert main(["import", "stars", str(path), "--out", str(tmp_path / "run")]) == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and "weights.p" in lines[0] and problem in lines[0], lines
    assert not marker.exists() and not (tmp_path / "run").exists()
