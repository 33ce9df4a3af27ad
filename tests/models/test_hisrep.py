"""HisRepItself (docs/models/gcn.md#hisrepitself): attention + graph network written out from that page, roll-outs,
parameter count."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from posecast.config import load_config
from posecast.errors import InputError
from posecast.models import build_model, model_config, parameter_count

from .test_ltd import dct_rows, randomized, reference_gcn, spl_parameters


def tiny(kernel: int, out: int, frames: int):
    options = {"input_frames": frames, "out": out, "kernel": kernel, "dct_n": 4, "d_model": 8, "stages": 1}
    model = build_model(model_config(backbone="hisrep", head="linear", hisrep=options), skeleton="h36m", rep="xyz")
    return randomized(model, seed=1), options


def conv_relu_twice(state: dict, name: str, x: np.ndarray) -> np.ndarray:
    """``Conv1d → ReLU → Conv1d → ReLU`` without bias on (B, C, F), tap by tap."""
    for layer in ("0", "2"):
        w = state[f"{name}.{layer}.weight"].double().numpy()  # (out, in, k)
        k = w.shape[2]
        frames = x.shape[2] - k + 1
        x = np.maximum(sum(np.einsum("oc,bcf->bof", w[:, :, j], x[:, :, j : j + frames]) for j in range(k)), 0)
    return x


def reference_hisrep(state: dict, seed: np.ndarray, num_frames: int, *, input_frames, out, kernel, dct_n, stages, **_):
    """docs/models/gcn.md#hisrepitself, each roll-out from scratch: keys of every kernel-frame sub-sequence of the
    first T − O frames of the history so far, values the DCT of every (kernel + O)-frame sub-sequence, the history
    grown by O frames."""
    history = seed[:, -input_frames:] * 1000.0
    length = kernel + out
    d = dct_rows(length)[:dct_n]
    preds = []
    while sum(p.shape[1] for p in preds) < num_frames:
        t = history.shape[1]
        keys = conv_relu_twice(state, "convK", history[:, : t - out].transpose(0, 2, 1) / 1000.0)  # (B, d, V)
        windows = np.stack([history[:, j : j + length] for j in range(t - length + 1)], axis=1)  # (B, V, L, N)
        values = np.einsum("kl,bvln->bvnk", d, windows).reshape(*windows.shape[:2], -1)  # (B, V, N·dct_n)
        query = conv_relu_twice(state, "convQ", history[:, -kernel:].transpose(0, 2, 1) / 1000.0)  # (B, d, 1)
        score = np.einsum("bd,bdv->bv", query[:, :, 0], keys) + 1e-15
        attended = np.einsum("bv,bvi->bi", score / score.sum(axis=1, keepdims=True), values).reshape(
            len(seed), -1, dct_n
        )
        padded = history[:, [t - kernel + i for i in range(kernel)] + [t - 1] * out]  # (B, L, N)
        inputs = np.concatenate([np.einsum("kl,bln->bnk", d, padded), attended], axis=2)
        coefficients = reference_gcn(state, inputs, stages=stages)[:, :, :dct_n]
        frames = np.einsum("kl,bnk->bln", d, coefficients)  # (B, L, N)
        preds.append(frames[:, -out:])
        history = np.concatenate([history, frames[:, -out:]], axis=1)
    return np.concatenate(preds, axis=1)[:, :num_frames] / 1000.0, frames


@pytest.mark.parametrize(("kernel", "out", "frames"), [(3, 3, 8), (4, 2, 9), (10, 10, 30)])
def test_predict_equals_the_roll_outs_written_out_from_the_spec(kernel, out, frames):
    model, options = tiny(kernel, out, frames)
    seed = np.cumsum(np.random.default_rng(0).normal(scale=0.05, size=(2, frames + 3, 66)), axis=1)
    expected, _ = reference_hisrep(model.state_dict(), seed, 7, **options)
    with torch.no_grad():
        pred = model.predict(torch.from_numpy(seed), 7)
    torch.testing.assert_close(pred, torch.from_numpy(expected), rtol=1e-5, atol=1e-7)  # float32 DCT buffers


def test_training_is_the_roll_outs_over_the_last_kernel_seed_frames_and_the_target():
    model, options = tiny(3, 3, 8)
    rng = np.random.default_rng(1)
    seed, target = (torch.from_numpy(np.cumsum(rng.normal(scale=0.05, size=(2, t, 66)), axis=1)) for t in (8, 4))
    with torch.no_grad():
        pred, truth, _ = model(seed, target[:, :3])
        long_pred, long_truth, _ = model(seed, target)  # 4 target frames: two roll-outs
    _, frames = reference_hisrep(model.state_dict(), seed.numpy(), 3, **options)
    torch.testing.assert_close(pred, torch.from_numpy(frames / 1000.0), rtol=1e-5, atol=1e-7)  # (B, 6, N)
    torch.testing.assert_close(truth, torch.cat([seed[:, -3:], target[:, :3]], dim=1))
    with torch.no_grad():
        torch.testing.assert_close(long_pred, torch.cat([pred[:, :3], model.predict(seed, 4)], dim=1))
    torch.testing.assert_close(long_truth, torch.cat([seed[:, -3:], target], dim=1))
    assert model.default_loss == "position"
    with pytest.raises(InputError, match="last 8 seed frames"):
        model.predict(seed[:, :7], 3)


def test_the_papers_configuration_has_the_papers_parameter_count():
    cfg = load_config("h36m3d/hisrep")
    with torch.device("meta"):
        model = build_model(cfg.model, skeleton="h36m", rep="xyz")
    assert parameter_count(model) == 3_415_952
    assert [m.kernel_size[0] for m in model.convK if isinstance(m, torch.nn.Conv1d)] == [6, 5]
    spl = load_config("h36m3d/hisrep-spl")
    with torch.device("meta"):
        model = build_model(spl.model, skeleton="h36m", rep="xyz")
    gc7 = 66 * 66 + 256 * 40 + 40
    assert parameter_count(model) == 3_415_952 - gc7 + spl_parameters("h36m", 256, 40, 64)


def test_options_that_leave_no_key_are_refused():
    with pytest.raises(InputError, match="too short"):
        model_config(backbone="hisrep", hisrep={"input_frames": 15})
    with pytest.raises(InputError, match="dct_n=30 exceeds"):
        model_config(backbone="hisrep", hisrep={"dct_n": 30})
