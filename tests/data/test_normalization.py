"""Normalizer: round trips, the variance quirk versus std, the 1e-4 floor, saving."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from posecast.data.normalization import Normalizer, fit_normalizer
from posecast.data.synthetic import write_synthetic_store


def _features(seed=0):
    rng = np.random.default_rng(seed)
    x = rng.normal(size=(50, 20, 4)) * np.array([0.5, 3.0, 1e-3, 1.0]) + np.array([1.0, -2.0, 0.3, 0.0])
    return x.astype(np.float32)


@pytest.mark.parametrize("mode", ["variance", "std", "none"])
def test_round_trip_torch_and_numpy(mode):
    x = _features()
    norm = Normalizer(mode).fit(x)
    t = torch.from_numpy(x).reshape(10, 5, 20, 4)  # any leading shape
    y = norm.normalize(t)
    assert y.dtype == torch.float32 and y.shape == t.shape
    torch.testing.assert_close(norm.denormalize(y), t, atol=1e-5, rtol=1e-5)
    np.testing.assert_allclose(norm.denormalize(norm.normalize(x)), x, atol=1e-5)


def test_variance_vs_std_and_floor():
    x = _features()
    flat = x.reshape(-1, 4).astype(np.float64)
    var, mean = flat.var(axis=0), flat.mean(axis=0)
    v = Normalizer("variance").fit(x)
    s = Normalizer("std").fit(x)
    np.testing.assert_allclose(v.mean, mean, rtol=1e-6)
    np.testing.assert_allclose(v.scale[[0, 1, 3]], var[[0, 1, 3]], rtol=1e-6)  # SPL divides by the variance
    np.testing.assert_allclose(s.scale[[0, 1, 3]], np.sqrt(var[[0, 1, 3]]), rtol=1e-6)
    assert var[2] < 1e-4 and v.scale[2] == 1.0 and s.scale[2] == 1.0  # near-constant channel
    y = s.normalize(flat)
    np.testing.assert_allclose(y[:, [0, 1, 3]].std(axis=0), 1.0, rtol=1e-5)
    none = Normalizer("none").fit(x)
    np.testing.assert_array_equal(none.normalize(x), x)


def test_chunked_fit_equals_full_and_state_dict(tmp_path):
    x = _features(3)
    full = Normalizer("std").fit(x, chunk_frames=10**9)
    chunked = Normalizer("std").fit(x, chunk_frames=7)
    np.testing.assert_allclose(chunked.mean, full.mean, rtol=1e-10)
    np.testing.assert_allclose(chunked.scale, full.scale, rtol=1e-10)
    torch.save(full.state_dict(), tmp_path / "norm.pt")
    loaded = Normalizer.from_state_dict(torch.load(tmp_path / "norm.pt"))
    assert loaded.mode == "std"
    np.testing.assert_array_equal(loaded.normalize(x), full.normalize(x))
    with pytest.raises(ValueError, match="unknown normalization mode"):
        Normalizer("minmax")
    with pytest.raises(RuntimeError, match="not fitted"):
        Normalizer().normalize(x)
    with pytest.raises(ValueError, match="4 channels, input has 3"):
        full.normalize(x[..., :3])


def test_fit_normalizer_on_store(tmp_path):
    store = write_synthetic_store(tmp_path / "s", 5, seed=0, length=50)
    norm = fit_normalizer(store, rep="rotmat", mode="variance")
    assert norm.num_channels == 135
    assert (norm.scale > 0).all()
