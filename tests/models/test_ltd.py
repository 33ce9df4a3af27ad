"""LTD (docs/models/gcn.md#ltd): a forward pass written out from that page, the paper's parameter count, the training
pair."""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch

from posecast.config import load_config
from posecast.errors import InputError
from posecast.models import LTD, build_model, model_config, parameter_count
from posecast.skeleton import get_skeleton

TINY = {"input_frames": 4, "output_frames": 3, "dct_n": 5, "hidden": 8, "stages": 2, "dropout": 0.0}


def randomized(model: torch.nn.Module, seed: int = 0) -> torch.nn.Module:
    """Every parameter and BatchNorm statistic drawn at random (so no term is trivially 0 or 1), float64, eval."""
    gen = torch.Generator().manual_seed(seed)
    with torch.no_grad():
        for name, t in model.state_dict().items():
            if name.endswith("running_var"):
                t.copy_(torch.rand(t.shape, generator=gen) + 0.5)
            elif t.is_floating_point():
                t.copy_(torch.randn(t.shape, generator=gen) * 0.3)
    return model.double().eval()


def dct_rows(n: int) -> np.ndarray:
    """The orthonormal DCT-II, written out: D[k, i] = w_k cos(π (i + ½) k / n)."""
    d = np.zeros((n, n))
    for k in range(n):
        for i in range(n):
            d[k, i] = math.sqrt((1 if k == 0 else 2) / n) * math.cos(math.pi * (i + 0.5) * k / n)
    return d


def reference_gcn(state: dict, x: np.ndarray, *, stages: int, prefix: str = "gcn.") -> np.ndarray:
    """The graph network of docs/models/gcn.md#the-graph-network in eval mode on (B, node_n, F) numpy, from a
    state_dict."""
    p = {k: v.double().numpy() for k, v in state.items() if k.startswith(prefix)}

    def gc(name, h):
        return p[f"{prefix}{name}.att"] @ (h @ p[f"{prefix}{name}.weight"]) + p[f"{prefix}{name}.bias"]

    def bn(name, h):
        flat = h.reshape(h.shape[0], -1)
        mean, var = p[f"{prefix}{name}.running_mean"], p[f"{prefix}{name}.running_var"]
        out = (flat - mean) / np.sqrt(var + 1e-5) * p[f"{prefix}{name}.weight"] + p[f"{prefix}{name}.bias"]
        return out.reshape(h.shape)

    y = np.tanh(bn("bn1", gc("gc1", x)))
    for s in range(stages):
        z = np.tanh(bn(f"gcbs.{s}.bn1", gc(f"gcbs.{s}.gc1", y)))
        z = np.tanh(bn(f"gcbs.{s}.bn2", gc(f"gcbs.{s}.gc2", z)))
        y = z + y
    return gc("gc7", y) + x


def reference_ltd(state: dict, seed: np.ndarray, *, input_frames, output_frames, dct_n, stages, **_) -> np.ndarray:
    """seed (B, Ts, N) in metres → all I + O frames (B, L, N) in mm, as docs/models/gcn.md#ltd describes LTD."""
    x = seed[:, -input_frames:] * 1000.0
    padded = x[:, list(range(input_frames)) + [input_frames - 1] * output_frames]  # the last frame repeated
    d = dct_rows(input_frames + output_frames)[:dct_n]
    coefficients = np.einsum("ki,bin->bnk", d, padded)  # (B, N, dct_n)
    out = reference_gcn(state, coefficients, stages=stages)
    return np.einsum("ki,bnk->bin", d, out)  # the inverse DCT of the kept coefficients


def tiny_ltd(**extra) -> LTD:
    model = build_model(model_config(backbone="ltd", head="linear", ltd={**TINY, **extra}), skeleton="h36m", rep="xyz")
    return randomized(model)


def test_forward_equals_the_pass_written_out_from_the_spec():
    model = tiny_ltd()
    seed = np.random.default_rng(0).normal(scale=0.3, size=(3, 6, 66))
    frames = reference_ltd(model.state_dict(), seed, **TINY)
    with torch.no_grad():
        pred = model.predict(torch.from_numpy(seed), 3)
    # the model's DCT buffers are float32: 1e-7 m (1e-4 mm) is their precision
    torch.testing.assert_close(pred, torch.from_numpy(frames[:, 4:] / 1000.0), rtol=1e-5, atol=1e-7)


def test_training_returns_all_frames_and_the_seed_and_target_they_match():
    """The authors' pair: all I + O frames reconstructed against the I seed and O target frames (metres)."""
    model = tiny_ltd()
    rng = np.random.default_rng(1)
    seed, target = (torch.from_numpy(rng.normal(scale=0.3, size=(2, t, 66))) for t in (6, 3))
    with torch.no_grad():
        pred, truth, extra = model(seed, target)
    expected = torch.from_numpy(reference_ltd(model.state_dict(), seed.numpy(), **TINY) / 1000.0)
    torch.testing.assert_close(pred, expected, rtol=1e-5, atol=1e-7)  # the DCT buffers are float32
    torch.testing.assert_close(truth, torch.cat([seed[:, -4:], target], dim=1))
    assert model.default_loss == "position" and float(extra) == 0.0
    with torch.no_grad():  # a longer target: the roll-outs predict reads
        long_pred, long_truth, _ = model(seed, torch.cat([target, target[:, :2]], dim=1))
        torch.testing.assert_close(long_pred[:, 4:], model.predict(seed, 5))
    assert long_truth.shape[1] == 4 + 5
    with pytest.raises(InputError, match="last 4 seed frames"):
        model.predict(seed[:, :3], 3)


def test_more_frames_are_roll_outs_on_the_models_own_output():
    model = tiny_ltd()
    seed = torch.from_numpy(np.random.default_rng(2).normal(scale=0.3, size=(2, 4, 66)))
    with torch.no_grad():
        first = model.predict(seed, 3)
        both = model.predict(seed, 5)
        second = model.predict(torch.cat([seed, first], dim=1), 2)
    torch.testing.assert_close(both, torch.cat([first, second], dim=1))


def test_the_papers_configuration_has_the_papers_parameter_count():
    cfg = load_config("h36m3d/ltd")
    with torch.device("meta"):
        model = build_model(cfg.model, skeleton="h36m", rep="xyz")
    assert parameter_count(model) == 2_555_275
    assert (model.input_frames, model.output_frames, model.gcn.gcbs[0].do.p) == (10, 25, 0.5)


def spl_parameters(skeleton: str, hidden: int, out: int, spl_hidden: int) -> int:
    """A sparse SPL on the GCN output: per joint Linear(3·hidden + parent's 3·out → H)-ReLU-Linear(3·out)."""
    parents = get_skeleton(skeleton).modelled_parents("xyz")
    with_parent = sum(p >= 0 for p in parents)
    per_joint = spl_hidden * 3 * hidden + spl_hidden + spl_hidden * 3 * out + 3 * out
    return len(parents) * per_joint + with_parent * 3 * out * spl_hidden


def test_the_spl_variant_replaces_gc7_and_nothing_else():
    cfg = load_config("h36m3d/ltd-spl")
    with torch.device("meta"):
        model = build_model(cfg.model, skeleton="h36m", rep="xyz")
    gc7 = 66 * 66 + 256 * 35 + 35
    assert parameter_count(model) == 2_555_275 - gc7 + spl_parameters("h36m", 256, 35, 64)
    assert not hasattr(model.gcn, "gc7") and hasattr(model.gcn, "spl")


def test_positions_only_and_a_dct_within_the_window():
    with pytest.raises(InputError, match="supports the representations"):
        build_model(model_config(backbone="ltd", head="linear", ltd=TINY), skeleton="h36m", rep="rotmat")
    with pytest.raises(InputError, match="dct_n=40 exceeds"):
        model_config(backbone="ltd", ltd={"dct_n": 40})


def test_the_spl_output_layer_reads_a_joints_own_nodes_and_its_parents_prediction():
    """JointSPL: joint k = MLP_k([its 3 nodes' features, its parent's predicted 3·F]), by SPLHead.joint_layers."""
    from posecast.models.gcn import JointSPL
    from posecast.models.heads.spl import SPLConfig

    skeleton = get_skeleton("h36m")
    parents = skeleton.modelled_parents("xyz")
    layer = randomized(JointSPL(4, 2, skeleton=skeleton, options=SPLConfig(variant="sparse", hidden=5)))
    y = torch.randn(3, 66, 4, dtype=torch.float64)
    with torch.no_grad():
        out = layer(y).view(3, 22, 6)  # joint k's rows 3k … 3k+2, 2 coefficients each
        for k, parent in enumerate(parents):
            w1, b1, w2, b2 = layer.head.joint_layers(k)
            read = [y[:, 3 * k : 3 * k + 3].flatten(1)] + ([out[:, parent]] if parent >= 0 else [])
            torch.testing.assert_close(out[:, k], torch.relu(torch.cat(read, 1) @ w1.T + b1) @ w2.T + b2)
    parent = next(p for p in parents if p >= 0)  # a joint with children
    below = {parent}
    for k, p in enumerate(parents):  # parents precede children in index order
        if p in below:
            below.add(k)
    moved = y.clone()
    moved[:, 3 * parent : 3 * parent + 3] += 1.0  # only that joint's nodes change
    with torch.no_grad():
        changed = ((layer(moved).view(3, 22, 6) - out).abs().amax(dim=(0, 2)) > 0).tolist()
    assert changed == [k in below for k in range(22)]  # it and its descendants, through the predictions, no other


def test_the_gcn_line_trains_end_to_end_on_a_store(small_h36m_store, tmp_path):
    """A few steps of the tiny LTD and HisRep-SPL through ``posecast train``: finite losses, a run that evaluates."""
    from posecast.api import train

    tiny = [f"model.ltd.{k}={v}" for k, v in TINY.items()] + ["train.max_steps=3", "train.validate_every=0"]
    train("h36m3d/ltd-cpu", tiny, data=small_h36m_store, out=tmp_path / "ltd", progress=False)
    hisrep = ["model.hisrep.d_model=8", "model.hisrep.stages=1", "train.max_steps=3", "train.validate_every=0"]
    train("h36m3d/hisrep-spl-cpu", hisrep, data=small_h36m_store, out=tmp_path / "hisrep", progress=False)
    import json

    for run in ("ltd", "hisrep"):
        losses = [json.loads(line).get("loss") for line in (tmp_path / run / "log.jsonl").read_text().splitlines()]
        assert all(np.isfinite(x) for x in losses if x is not None)


def test_a_graph_convolution_of_a_batch_is_each_samples_and_keeps_its_gradients():
    """att @ (x W) + b computed as one batched product: the values and gradients of the plain matrix
    formula to float rounding, for a batch and for a single (node_n, F) sample."""
    from posecast.models.gcn import GraphConvolution

    torch.manual_seed(0)
    gc = GraphConvolution(12, 7, node_n=9)
    x = torch.randn(4, 9, 12, requires_grad=True)
    out = gc(x)
    for b in range(4):
        torch.testing.assert_close(out[b], gc(x[b]))
    g = torch.randn_like(out)
    ours = torch.autograd.grad(out, (x, gc.weight, gc.att, gc.bias), g)
    plain = torch.matmul(gc.att, torch.matmul(x, gc.weight)) + gc.bias  # the formula as written
    expected = torch.autograd.grad(plain, (x, gc.weight, gc.att, gc.bias), g)
    torch.testing.assert_close(plain, out)
    for a, b in zip(ours, expected):
        torch.testing.assert_close(a, b)
