"""HumanMAC: the authors' parameter counts, the cosine schedule and one DDIM step against written-out formulas,
one masked completion written out, seeded sampling of all chains in one batch, the training objective and its
augmentation, and the SPL per token."""

from __future__ import annotations

import math

import pytest
import torch

from posecast.errors import InputError
from posecast.models import build_model, model_config, parameter_count
from posecast.models import diffusion as dif
from posecast.models.dct import dct_matrix
from posecast.models.heads import SPLHead
from posecast.models.humanmac import HumanMAC, HumanMACConfig, timestep_embedding

SMALL = {"coefficients": 4, "blocks": 2, "width": 16, "ffn": 24, "heads": 2, "dropout": 0.0, "ddim_steps": 10}


def build(skeleton, *, head: str = "linear", **options) -> HumanMAC:
    torch.manual_seed(0)
    cfg = model_config(
        backbone="humanmac", head=head, humanmac={**SMALL, **options}, spl={"variant": "sparse", "hidden": 8}
    )
    return build_model(cfg, skeleton=skeleton, rep="xyz")


def randomize(model: HumanMAC, scale: float = 0.1) -> HumanMAC:
    """Random weights everywhere (the zero-initialised layers too), so that every path of the network shows."""
    with torch.no_grad():
        for p in model.parameters():
            p.copy_(scale * torch.randn_like(p))
    return model


@pytest.mark.parametrize(
    ("which", "options", "expected"),
    [("humaneva", {}, 14_451_754), ("h36m", {"coefficients": 20, "blocks": 8}, 28_401_712)],
)
def test_parameter_counts_are_the_authors(which, options, expected, humaneva_skeleton, h36m17_skeleton):
    skeleton = humaneva_skeleton if which == "humaneva" else h36m17_skeleton
    with torch.device("meta"):
        model = build_model(
            model_config(backbone="humanmac", head="linear", humanmac=options), skeleton=skeleton, rep="xyz"
        )
    assert parameter_count(model) == expected


# --- the schedule and the DDIM step ---------------------------------------------------------------


def test_the_cosine_schedule_is_the_written_out_formula_and_gives_the_check_values():
    betas = dif.cosine_betas(1000)

    def alpha_bar(t: float) -> float:
        return math.cos((t / 1000 + 0.008) / 1.008 * math.pi / 2) ** 2

    written = [min(1 - alpha_bar(t + 1) / alpha_bar(t), 0.999) for t in range(1000)]
    # float32, as the authors compute it: within float32's cancellation error of the formula
    torch.testing.assert_close(betas, torch.tensor(written, dtype=torch.float64), rtol=1e-4, atol=5e-7)
    exact = dif.cosine_betas(1000, dtype=torch.float64)
    torch.testing.assert_close(exact, torch.tensor(written, dtype=torch.float64), rtol=1e-12, atol=1e-15)
    assert (round(float(betas[0]), 7), round(float(betas[499]), 5)) == (4.12e-5, 3.15e-3)
    assert (round(float(betas[998]), 3), round(float(betas[999]), 6)) == (0.750, 0.999)
    alpha = dif.cumulative_alphas(betas)
    assert round(float(alpha[500]), 4) == 0.4923
    assert float(alpha[0]) == pytest.approx(1 - float(betas[0]))  # ᾱ_0 includes step 0: not 1


def test_the_ddim_levels_are_the_authors_step_schedule():
    levels = dif.ddim_levels(1000, 100)
    assert len(levels) == 100 and levels[0] == (991, 981) and levels[-2] == (11, 1) and levels[-1] == (1, 0)
    assert dif.ddim_levels(1000, 20)[:2] == [(951, 901), (901, 851)]
    with pytest.raises(ValueError, match="ddim_steps"):
        dif.ddim_levels(10, 11)


@pytest.mark.parametrize("target", ["noise", "x0"])
def test_one_ddim_step_is_the_written_out_update(target, humaneva_skeleton, monkeypatch):
    model = build(humaneva_skeleton, target=target).double().eval()
    x = torch.randn(3, 4, 42, dtype=torch.float64)
    out = torch.randn(3, 4, 42, dtype=torch.float64)  # what the network says
    monkeypatch.setattr(model.net, "forward", lambda *args: out)
    t, t_prev = 601, 591
    step = model.denoise_step(x, t, t_prev, torch.zeros_like(x), torch.ones(3, dtype=torch.bool))
    a = float(dif.cumulative_alphas(dif.cosine_betas(1000))[t])
    a_prev = float(dif.cumulative_alphas(dif.cosine_betas(1000))[t_prev])
    if target == "noise":
        eps, x0 = out, (x - math.sqrt(1 - a) * out) / math.sqrt(a)
    else:
        eps, x0 = (x - math.sqrt(a) * out) / math.sqrt(1 - a), out
    torch.testing.assert_close(step, math.sqrt(a_prev) * x0 + math.sqrt(1 - a_prev) * eps)


# --- masked completion ------------------------------------------------------------------------------


def test_one_masked_completion_is_the_written_out_splice(humaneva_skeleton):
    """Small arrays, T = 6 frames, n = 4 coefficients, 2 observed frames: the DCT written out as cosines, the
    observation noised to t', both to time, spliced, back."""
    model = build(humaneva_skeleton).double()
    frames, n, seen, t_prev = 6, 4, 2, 300
    g = torch.Generator().manual_seed(0)
    x, cond, noise = (torch.randn(2, n, 42, generator=g, dtype=torch.float64) for _ in range(3))
    dct = torch.tensor(
        [
            [
                math.sqrt((1 if k == 0 else 2) / frames) * math.cos(math.pi * (i + 0.5) * k / frames)
                for i in range(frames)
            ]
            for k in range(n)
        ],
        dtype=torch.float64,
    )  # (n, T)
    a = float(dif.cumulative_alphas(dif.cosine_betas(1000))[t_prev])
    known = dct.T @ (math.sqrt(a) * cond + math.sqrt(1 - a) * noise)  # (2, T, D)
    unknown = dct.T @ x
    spliced = torch.cat([known[:, :seen], unknown[:, seen:]], dim=1)
    got = model.complete(x, cond, noise, t_prev, seen=seen, dct=dct, idct=dct.T.contiguous())
    torch.testing.assert_close(got, dct @ spliced)
    ours, inverse = model._dct(frames, x)
    torch.testing.assert_close(ours, dct) and torch.testing.assert_close(inverse, dct.T)


def test_after_the_last_completion_the_observed_frames_are_close_to_the_observation_not_equal(
    humaneva_skeleton, smooth_windows
):
    """At the last level (t' = 0, noise std √(1 − ᾱ_0) ≈ 0.006) the observed frames come back from the
    noised observation, spliced with the future and projected onto the n kept frequencies: close to the
    observation (HumanEva-I sizes: 15 + 60 frames, n = 10, a smooth window whose future x continues it), not
    equal — the projection and the residual noise move them."""
    model = build(humaneva_skeleton, coefficients=10).double()
    window = smooth_windows(4, 75, 42, seed=3).double()
    seed = window[:, :15]
    dct, idct = model._dct(75, window)
    cond = dct @ model._padded(seed, 75)
    x = dct @ window  # the future the chain has reached: the true one
    noise = torch.randn(cond.shape, generator=torch.Generator().manual_seed(0), dtype=torch.float64)
    observed = (idct @ model.complete(x, cond, noise, 0, seen=15, dct=dct, idct=idct))[:, :15]
    error = (observed - seed).abs()
    assert float(error.max()) < 0.05  # metres: within 5 cm everywhere
    assert float(error.mean()) < 0.01
    assert float(error.max()) > 1e-4  # but not the observation itself


# --- sampling ------------------------------------------------------------------------------------


@pytest.mark.parametrize("target", ["noise", "x0"])
def test_sampling_is_seeded_shaped_and_independent_of_the_chunk_size(target, humaneva_skeleton, smooth_windows):
    model = randomize(build(humaneva_skeleton, target=target)).eval()
    seed = smooth_windows(3, 5, 42)
    draws = [model.sample(seed, 6, 4, generator=torch.Generator().manual_seed(s)) for s in (0, 0, 1)]
    assert draws[0].shape == (3, 4, 6, 42) and bool(torch.isfinite(draws[0]).all())
    torch.testing.assert_close(draws[0], draws[1], rtol=0, atol=0)
    assert not torch.allclose(draws[0], draws[2])
    chunked = build(humaneva_skeleton, target=target, chunk=5)
    chunked.load_state_dict(model.state_dict())
    torch.testing.assert_close(chunked.eval().sample(seed, 6, 4, generator=torch.Generator().manual_seed(0)), draws[0])


def test_sampling_runs_every_chain_of_every_seed_in_one_network_call_a_step(humaneva_skeleton, smooth_windows):
    model = build(humaneva_skeleton).eval()
    calls = []
    forward = model.net.forward
    model.net.forward = lambda x, *args: calls.append(x.shape[0]) or forward(x, *args)
    model.sample(smooth_windows(3, 5, 42), 6, 4)
    assert calls == [12] * SMALL["ddim_steps"]  # B·K rows at each of the DDIM steps


def test_the_condition_coin_drops_it_for_whole_sample_indices(humaneva_skeleton, smooth_windows):
    """mod_test = 0: no sample sees the condition (changing its embedding changes nothing); 1: all do."""
    seed = smooth_windows(2, 5, 42)
    for mod_test, matters in ((0.0, False), (1.0, True)):
        model = randomize(build(humaneva_skeleton, mod_test=mod_test)).eval()
        first = model.sample(seed, 6, 3, generator=torch.Generator().manual_seed(0))
        with torch.no_grad():
            model.net.cond.weight.add_(1.0)
        second = model.sample(seed, 6, 3, generator=torch.Generator().manual_seed(0))
        assert (not torch.allclose(first, second)) == matters


def test_predict_is_the_noise_free_chain(humaneva_skeleton, smooth_windows):
    model = randomize(build(humaneva_skeleton)).eval()
    seed = smooth_windows(2, 5, 42)
    pred = model.predict(seed, 6)
    keep = torch.ones(1, dtype=torch.bool)
    torch.testing.assert_close(pred, model._chains(seed, 6, keep, generator=None, noise=False)[:, 0])
    torch.testing.assert_close(model.predict(seed, 6), pred, rtol=0, atol=0)


def test_too_few_frames_for_the_coefficients_is_an_input_error(humaneva_skeleton):
    model = build(humaneva_skeleton)
    with pytest.raises(InputError, match="coefficients=4 of a 3-frame window"):
        model.sample(torch.zeros(1, 2, 42), 1, 2)


# --- training ------------------------------------------------------------------------------------


@pytest.mark.parametrize("target", ["noise", "x0"])
def test_the_training_objective_is_the_mse_of_the_prediction_on_the_noised_window(
    target, humaneva_skeleton, smooth_windows
):
    model = randomize(build(humaneva_skeleton, target=target)).eval()  # eval: no augmentation, no dropout
    window = smooth_windows(3, 9, 42)
    seed, future = window[:, :4], window[:, 4:]
    torch.manual_seed(5)
    out = model(seed, future)
    torch.manual_seed(5)
    keep = torch.rand(()) < 1.0
    t = torch.randint(1, 1000, (3,))
    assert bool((t >= 1).all())
    dct, _ = model._dct(9, window)
    x0 = dct @ window
    noise = torch.randn_like(x0)
    a = dif.cumulative_alphas(dif.cosine_betas(1000))[t].float()[:, None, None]
    x_t = a.sqrt() * x0 + (1 - a).sqrt() * noise
    pred = model.net(x_t, t, dct @ model._padded(seed, 9), keep.expand(3))
    goal = noise if target == "noise" else x0
    torch.testing.assert_close(out.target, goal)
    torch.testing.assert_close(out.pred, pred)
    torch.testing.assert_close(out.extra_loss, (pred - goal).square().mean())
    assert model.default_loss == "none" and set(model.loss_terms) == {"mse"}


def test_training_levels_cover_one_to_s_minus_one(humaneva_skeleton, smooth_windows, monkeypatch):
    model = build(humaneva_skeleton, steps=4, ddim_steps=2).eval()
    seen = []
    forward = model.net.forward
    model.net.forward = lambda x, t, *args: seen.append(t) or forward(x, t, *args)
    window = smooth_windows(256, 6, 42)
    model(window[:, :3], window[:, 3:])
    assert set(torch.cat(seen).tolist()) == {1, 2, 3}


@pytest.mark.parametrize(("mod_train", "trained"), [(1.0, True), (0.0, False)])
def test_the_condition_is_dropped_for_the_whole_batch_with_probability_one_minus_mod_train(
    mod_train, trained, humaneva_skeleton, smooth_windows
):
    model = randomize(build(humaneva_skeleton, mod_train=mod_train))
    window = smooth_windows(4, 9, 42)
    model(window[:, :4], window[:, 4:]).extra_loss.backward()
    assert bool(model.net.cond.weight.grad.abs().sum() > 0) == trained


def test_the_augmentation_rotates_about_the_vertical_axis_and_negates_horizontal_axes(
    humaneva_skeleton, smooth_windows
):
    """Once a batch: the vertical coordinate (z for the positions stores) is kept, the horizontal plane moves by
    an orthogonal map (a rotation, negations), the same for every frame and joint; seeded by torch's RNG."""
    model = build(humaneva_skeleton)
    window = smooth_windows(2, 5, 42)
    joints = window.unflatten(-1, (14, 3))
    outcomes = set()
    for s in range(12):
        torch.manual_seed(s)
        moved = model._augment(window).unflatten(-1, (14, 3))
        torch.manual_seed(s)
        torch.testing.assert_close(model._augment(window).unflatten(-1, (14, 3)), moved)  # seeded
        torch.testing.assert_close(moved[..., 2], joints[..., 2])  # z kept
        map_ = torch.linalg.lstsq(joints[..., :2].reshape(-1, 2), moved[..., :2].reshape(-1, 2)).solution  # (2, 2)
        torch.testing.assert_close(map_.T @ map_, torch.eye(2), atol=1e-5, rtol=0)  # orthogonal
        outcomes.add((round(float(torch.det(map_))), bool(torch.allclose(map_, torch.eye(2), atol=1e-5))))
    assert outcomes >= {(1, True), (1, False), (-1, False)}  # unchanged, rotated, mirrored all occur
    y_up = build(humaneva_skeleton, vertical="y")
    torch.manual_seed(0)
    torch.testing.assert_close(y_up._augment(window).unflatten(-1, (14, 3))[..., 1], joints[..., 1])


def test_a_few_training_steps_lower_the_loss(humaneva_skeleton, smooth_windows):
    model = build(humaneva_skeleton, target="x0", coefficients=6, augment=False)
    window = smooth_windows(32, 12, 42)
    seed, future = window[:, :4], window[:, 4:]

    def fixed_loss() -> float:  # the same levels and noise before and after
        model.eval()
        torch.manual_seed(99)
        with torch.no_grad():
            loss = float(model(seed, future).extra_loss)
        model.train()
        return loss

    before = fixed_loss()
    opt = torch.optim.Adam(model.parameters(), lr=3e-3)
    torch.manual_seed(0)
    for _ in range(40):
        loss = model(seed, future).extra_loss
        opt.zero_grad()
        loss.backward()
        opt.step()
    after = fixed_loss()
    assert after < 0.7 * before, (before, after)


# --- the options -----------------------------------------------------------------------------------


def test_the_options_refuse_what_the_network_cannot_be(humaneva_skeleton):
    with pytest.raises(InputError, match="model.humanmac.blocks=3: the long skips"):
        HumanMACConfig(blocks=3)
    with pytest.raises(InputError, match="width=10 must be a multiple of model.humanmac.heads=4"):
        HumanMACConfig(width=10, heads=4)
    with pytest.raises(InputError, match="ddim_steps=1000 must be below model.humanmac.steps=1000"):
        HumanMACConfig(ddim_steps=1000)
    with pytest.raises(InputError, match="target=noise with head spl"):
        build(humaneva_skeleton, head="spl")


def test_the_timestep_embedding_is_cos_then_sin():
    emb = timestep_embedding(torch.tensor([0, 3]), 6)
    freqs = [math.exp(-math.log(10000) * i / 3) for i in range(3)]
    expected = [[math.cos(t * f) for f in freqs] + [math.sin(t * f) for f in freqs] for t in (0, 3)]
    torch.testing.assert_close(emb, torch.tensor(expected))
    assert timestep_embedding(torch.tensor([1]), 5).shape == (1, 5)


def test_the_dct_is_posecasts_one_dct(humaneva_skeleton):
    model = build(humaneva_skeleton)
    dct, idct = model._dct(8, torch.zeros(1))
    torch.testing.assert_close(dct, dct_matrix(8)[:4].float())
    torch.testing.assert_close(idct, dct_matrix(8).T[:, :4].float())


# --- the SPL per token -----------------------------------------------------------------------------


def test_the_spl_predicts_each_tokens_joints_from_their_parents_in_the_same_token(humaneva_skeleton):
    """Jacobian of the head w.r.t. the joint predictions it reads, the context fixed: a joint's coefficients
    depend on its parent's coefficients of the same token (frequency) only; the roots' children on none."""
    model = build(humaneva_skeleton, head="spl", target="x0").double()
    head = model.net.head
    assert isinstance(head, SPLHead) and not head.output_weight.any() and not head.output_bias.any()
    with torch.no_grad():
        head.output_weight.normal_()
    parents = [p - 1 for p in humaneva_skeleton.parents[1:]]
    context = torch.randn(4, 16, dtype=torch.float64)  # 4 tokens
    given = torch.randn(4, 42, dtype=torch.float64)
    jacobian = torch.autograd.functional.jacobian(lambda g: head(context, joint_inputs=g), given)  # (4, 42, 4, 42)
    blocks = jacobian.view(4, 14, 3, 4, 14, 3).abs().sum((2, 5)) > 0  # (token, joint, token, joint)
    expected = torch.zeros(4, 14, 4, 14, dtype=torch.bool)
    for token in range(4):
        for k, p in enumerate(parents):
            if p >= 0:
                expected[token, k, token, p] = True
    assert torch.equal(blocks, expected)


def test_the_spl_variant_starts_predicting_zero_coefficients(humaneva_skeleton, smooth_windows):
    model = build(humaneva_skeleton, head="spl", target="x0").eval()
    window = smooth_windows(2, 9, 42)
    out = model(window[:, :4], window[:, 4:])
    assert not out.pred.detach().any()  # x̂₀ = 0 at the start, as the authors' zero output layer
