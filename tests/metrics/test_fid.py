"""FID (BeLFusion's protocol): the classifier's layout and features against the GRU equations written out, its
file read with weights_only, the Fréchet distance against closed forms, streamed moments, seeded initial states."""

import numpy as np
import pytest
import torch
from torch.testing import assert_close

from posecast.errors import InputError
from posecast.metrics.fid import (
    FeatureMoments,
    FIDClassifier,
    FIDScorer,
    frechet_distance,
    initial_states,
    load_fid_classifier,
)

BELFUSION_LAYOUT = {  # models/fid_classifier.py: GRU(48, 128, 2), linear1 128 → 30, linear2 30 → 15
    "recurrent.weight_ih_l0": (384, 48),
    "recurrent.weight_hh_l0": (384, 128),
    "recurrent.bias_ih_l0": (384,),
    "recurrent.bias_hh_l0": (384,),
    "recurrent.weight_ih_l1": (384, 128),
    "recurrent.weight_hh_l1": (384, 128),
    "recurrent.bias_ih_l1": (384,),
    "recurrent.bias_hh_l1": (384,),
    "linear1.weight": (30, 128),
    "linear1.bias": (30,),
    "linear2.weight": (15, 30),
    "linear2.bias": (15,),
}


def tiny(seed=0) -> FIDClassifier:
    torch.manual_seed(seed)
    return FIDClassifier(input_size=6, hidden_size=5, num_layers=2).eval()


def gru_by_hand(model: FIDClassifier, motion: torch.Tensor, initial: torch.Tensor) -> torch.Tensor:
    """r, z, n gates of each layer, frame by frame (torch.nn.GRU's equations), then tanh(linear1(h_T))."""
    state = dict(model.state_dict())
    sig = torch.sigmoid
    x = motion  # (B, T, D)
    for layer in range(model.recurrent.num_layers):
        w_i, w_h = state[f"recurrent.weight_ih_l{layer}"], state[f"recurrent.weight_hh_l{layer}"]
        b_i, b_h = state[f"recurrent.bias_ih_l{layer}"], state[f"recurrent.bias_hh_l{layer}"]
        h, outputs = initial[layer], []
        for t in range(x.shape[1]):
            gi, gh = x[:, t] @ w_i.T + b_i, h @ w_h.T + b_h
            (ir, iz, i_n), (hr, hz, hn) = gi.chunk(3, -1), gh.chunk(3, -1)
            r, z = sig(ir + hr), sig(iz + hz)
            n = torch.tanh(i_n + r * hn)
            h = (1 - z) * n + z * h
            outputs.append(h)
        x = torch.stack(outputs, 1)
    return torch.tanh(x[:, -1] @ state["linear1.weight"].T + state["linear1.bias"])


def test_the_classifier_has_belfusions_state_dict_layout():
    shapes = {key: tuple(value.shape) for key, value in FIDClassifier().state_dict().items()}
    assert shapes == BELFUSION_LAYOUT


def test_features_equal_the_gru_equations_written_out():
    model = tiny()
    motion, initial = torch.randn(3, 7, 6), torch.randn(2, 3, 5)
    with torch.no_grad():
        assert_close(model.features(motion, initial), gru_by_hand(model, motion, initial))
        assert_close(model.features(motion), gru_by_hand(model, motion, torch.zeros(2, 3, 5)))
        assert model(motion).shape == (3, 15)


def test_a_saved_classifier_loads_with_weights_only(tmp_path):
    model = tiny(1)
    path = tmp_path / "h36m_classifier.pth"
    torch.save({"model": model.state_dict()}, path)
    loaded = load_fid_classifier(path)
    motion = torch.randn(2, 4, 6)
    with torch.no_grad():
        assert_close(loaded.features(motion), model.features(motion))
    assert not loaded.training


def test_a_foreign_file_is_one_input_error(tmp_path):
    wrong = tmp_path / "wrong.pth"
    torch.save({"model": {"linear1.weight": torch.zeros(30, 128)}}, wrong)
    with pytest.raises(InputError, match="wrong.pth: not BeLFusion's FID classifier layout"):
        load_fid_classifier(wrong)
    no_model = tmp_path / "plain.pth"
    torch.save({"state_dict": {}}, no_model)
    with pytest.raises(InputError, match="plain.pth: not an FID classifier"):
        load_fid_classifier(no_model)


def test_frechet_distance_closed_forms():
    rng = np.random.default_rng(0)
    x = rng.normal(size=(200, 4))
    mu, sigma = x.mean(0), np.cov(x, rowvar=False)
    assert frechet_distance(mu, sigma, mu, sigma) == pytest.approx(0, abs=1e-10)
    shift = np.array([0.3, -1.0, 2.0, 0.5])
    assert frechet_distance(mu, sigma, mu + shift, sigma) == pytest.approx(float(shift @ shift), rel=1e-10)
    # diagonal covariances: Σ_d (μ1 − μ2)² + σ1 + σ2 − 2√(σ1 σ2)
    s1, s2 = np.array([1.0, 2.0, 0.5, 3.0]), np.array([0.2, 2.0, 4.0, 1.0])
    want = float(shift @ shift + (s1 + s2 - 2 * np.sqrt(s1 * s2)).sum())
    assert frechet_distance(mu, np.diag(s1), mu + shift, np.diag(s2)) == pytest.approx(want, rel=1e-10)
    # rank-deficient covariances: the same closed form, no regularisation (Tr√ of the exact product)
    s1[2] = s2[1] = 0
    want = float(shift @ shift + (s1 + s2 - 2 * np.sqrt(s1 * s2)).sum())
    assert frechet_distance(mu, np.diag(s1), mu + shift, np.diag(s2)) == pytest.approx(want, rel=1e-10)
    assert frechet_distance(mu, np.diag(s1), mu, np.diag(s1)) == pytest.approx(0, abs=1e-12)


def test_feature_moments_in_chunks_equal_the_whole_sample():
    x = torch.randn(101, 5, dtype=torch.float64) * 3 + 7
    moments = FeatureMoments(5)
    for part in x.split([1, 40, 0, 60]):
        moments.add(part)
    assert moments.count == 101
    assert_close(moments.mean, x.mean(0))
    assert_close(moments.covariance(), torch.cov(x.T))  # unbiased (n − 1)


def test_initial_states_are_seeded_per_window_whatever_the_chunks():
    whole = initial_states([3, 4, 5], 2, layers=2, hidden=5, seed=7, stream=1)
    assert whole.shape == (2, 6, 5)
    assert_close(whole[:, 2:], initial_states([4, 5], 2, layers=2, hidden=5, seed=7, stream=1))
    assert not torch.equal(whole, initial_states([3, 4, 5], 2, layers=2, hidden=5, seed=8, stream=1))
    assert not torch.equal(whole, initial_states([3, 4, 5], 2, layers=2, hidden=5, seed=7, stream=0))


@pytest.mark.parametrize("initial_state", ["random", "zeros"])
def test_fid_scorer_equals_the_formula_on_all_features(initial_state):
    model = tiny(2)
    rng = np.random.default_rng(4)
    targets, pred = rng.normal(size=(6, 7, 6)).astype(np.float32), rng.normal(size=(6, 3, 7, 6)).astype(np.float32)
    scorer = FIDScorer(model, targets, initial_state=initial_state, seeds=(0, 1), rows=4)
    scorer.add([4, 5], pred[4:])
    scorer.add([0, 1, 2, 3], pred[:4])
    result = scorer.result()
    with torch.no_grad():
        values = []
        for seed in (0, 1) if initial_state == "random" else (None,):
            states = (None, None)
            if seed is not None:
                states = tuple(
                    initial_states(range(6), n, layers=2, hidden=5, seed=seed, stream=s) for n, s in ((1, 0), (3, 1))
                )
            truth = model.features(torch.as_tensor(targets), states[0]).double()
            samples = model.features(torch.as_tensor(pred).flatten(0, 1), states[1]).double()
            values.append(frechet_distance(truth.mean(0), torch.cov(truth.T), samples.mean(0), torch.cov(samples.T)))
    assert result["initial_state"] == initial_state
    assert result["seeds"] == ([0, 1] if initial_state == "random" else None)
    assert result["fid"] == pytest.approx(values, rel=1e-6)  # float32 features: batches of other sizes
    assert result["mean"] == pytest.approx(np.mean(values))
    assert result["std"] == pytest.approx(np.std(values, ddof=1) if len(values) > 1 else 0.0)
