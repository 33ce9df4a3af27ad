"""DLow: the authors' parameter counts, both losses against their definitions written out, seeded sampling
in one batched pass, the frozen VAE of stage 2, training that lowers the loss, and the SPL along the tree."""

from __future__ import annotations

import math

import pytest
import torch

from posecast.errors import InputError
from posecast.metrics.realism import bone_length_spread
from posecast.models import build_model, model_config, parameter_count
from posecast.models.dlow import DLow, dlow_loss, vae_loss
from posecast.models.heads import SPLHead

SMALL = {"nz": 6, "rnn": 10, "mlp": 12, "mlp_out": 8, "samples": 5, "map_mlp": 16, "map_mlp_out": 12}


def build(skeleton, *, head: str = "linear", stage: str = "vae", **options) -> DLow:
    torch.manual_seed(0)
    cfg = model_config(
        backbone="dlow", head=head, dlow={**SMALL, "stage": stage, **options}, spl={"variant": "sparse", "hidden": 8}
    )
    return build_model(cfg, skeleton=skeleton, rep="xyz")


@pytest.mark.parametrize(("which", "vae", "mapping"), [("humaneva", 717_174, 7_289_344), ("h36m", 725_292, 7_291_648)])
def test_parameter_counts_are_the_authors(which, vae, mapping, humaneva_skeleton, h36m17_skeleton):
    skeleton = humaneva_skeleton if which == "humaneva" else h36m17_skeleton
    with torch.device("meta"):  # the authors' sizes are the defaults
        stage1 = build_model(model_config(backbone="dlow", head="linear"), skeleton=skeleton, rep="xyz")
        stage2 = build_model(
            model_config(backbone="dlow", head="linear", dlow={"stage": "dlow"}), skeleton=skeleton, rep="xyz"
        )
    assert parameter_count(stage1) == vae and stage1.mapping is None
    assert parameter_count(stage2.vae) == vae and parameter_count(stage2.mapping) == mapping
    assert sum(p.numel() for p in stage2.parameters() if p.requires_grad) == mapping  # stage 2 trains the mapping


# --- the losses, written out ----------------------------------------------------------------------


def test_vae_loss_is_the_authors_definition():
    torch.manual_seed(1)
    b, t, d, nz = 3, 4, 6, 5
    pred, target, last = torch.randn(b, t, d), torch.randn(b, t, d), torch.randn(b, d)
    mu, logvar = torch.randn(b, nz), torch.randn(b, nz)
    total, terms = vae_loss(pred, target, last=last, mu=mu, logvar=logvar, beta=0.1, first_frame=1000.0)
    mse = sum(float((pred[i, s, j] - target[i, s, j]) ** 2) for i in range(b) for s in range(t) for j in range(d)) / b
    first = sum(float((last[i, j] - pred[i, 0, j]) ** 2) for i in range(b) for j in range(d)) / b
    kl = (
        sum(
            -0.5 * (1 + float(logvar[i, k]) - float(mu[i, k]) ** 2 - math.exp(float(logvar[i, k])))
            for i in range(b)
            for k in range(nz)
        )
        / b
    )
    assert terms["mse"].item() == pytest.approx(mse, rel=1e-5)
    assert terms["first_frame"].item() == pytest.approx(first, rel=1e-5)
    assert terms["kl"].item() == pytest.approx(kl, rel=1e-5)
    assert total.item() == pytest.approx(mse + 1000 * first + 0.1 * kl, rel=1e-5)


def test_dlow_loss_is_the_authors_definition():
    torch.manual_seed(2)
    b, k, t, d, nz = 2, 4, 3, 5, 6
    preds, target = torch.randn(b, k, t, d, dtype=torch.float64), torch.randn(b, t, d, dtype=torch.float64)
    a, mean = torch.randn(b, k, nz, dtype=torch.float64), torch.randn(b, k, nz, dtype=torch.float64)
    total, terms = dlow_loss(preds, target, a=a, b=mean, lambda_kl=1.0, lambda_j=50.0, scale=20.0, lambda_recon=2.0)
    # KL(N(b, diag a²) ‖ N(0, I)) summed over the latent's entries, averaged over the B·K latents
    kl = sum(
        -0.5 * (1 + math.log(float(a[i, s, j]) ** 2) - float(mean[i, s, j]) ** 2 - float(a[i, s, j]) ** 2)
        for i in range(b)
        for s in range(k)
        for j in range(nz)
    ) / (b * k)
    pairs = [(p, q) for p in range(k) for q in range(p + 1, k)]
    diversity = (
        sum(
            sum(math.exp(-float((preds[i, p] - preds[i, q]).square().sum()) / 20.0) for p, q in pairs) / len(pairs)
            for i in range(b)
        )
        / b
    )
    recon = sum(min(float((preds[i, s] - target[i]).square().sum()) for s in range(k)) for i in range(b)) / b
    assert terms["kl"].item() == pytest.approx(kl, rel=1e-10)
    assert terms["diversity"].item() == pytest.approx(diversity, rel=1e-10)
    assert terms["recon"].item() == pytest.approx(recon, rel=1e-10)
    assert total.item() == pytest.approx(kl + 50 * diversity + 2 * recon, rel=1e-10)


def test_the_diversity_term_is_one_for_equal_futures_and_falls_with_distance():
    same = torch.zeros(1, 3, 2, 2)
    _, terms = dlow_loss(
        same,
        same[:, 0],
        a=torch.ones(1, 3, 2),
        b=torch.zeros(1, 3, 2),
        lambda_kl=1,
        lambda_j=1,
        scale=1,
        lambda_recon=1,
    )
    assert terms["diversity"].item() == 1.0 and terms["kl"].item() == 0.0 and terms["recon"].item() == 0.0
    apart = torch.arange(3.0).view(1, 3, 1, 1).expand(1, 3, 2, 2)  # d² = 4·(p − q)²
    _, terms = dlow_loss(
        apart,
        apart[:, 0],
        a=torch.ones(1, 3, 2),
        b=torch.zeros(1, 3, 2),
        lambda_kl=1,
        lambda_j=1,
        scale=4,
        lambda_recon=1,
    )
    assert terms["diversity"].item() == pytest.approx((2 * math.exp(-1) + math.exp(-4)) / 3)


# --- stage 1 --------------------------------------------------------------------------------------


def test_the_vae_forward_returns_its_loss_and_decodes_the_posterior_mean_in_eval(humaneva_skeleton, smooth_windows):
    model = build(humaneva_skeleton)
    window = smooth_windows(3, 12, 42)
    seed, target = window[:, :4], window[:, 4:]
    model.eval()
    out = model(seed, target)
    h_x = model.vae.encode_x(seed)
    mu, logvar = model.vae.encode(h_x, target)
    torch.testing.assert_close(out.pred, model.vae.decode(h_x, seed[:, -1], mu, 8))
    expected, _ = vae_loss(out.pred, target, last=seed[:, -1], mu=mu, logvar=logvar, beta=0.01, first_frame=1000.0)
    torch.testing.assert_close(out.extra_loss, expected)
    assert model.default_loss == "none" and set(model.loss_terms) == {"mse", "first_frame", "kl"}
    model.train()
    torch.manual_seed(0)
    assert not torch.allclose(model(seed, target).pred, out.pred)  # training samples z = μ + ε·σ


def test_the_decoder_feeds_back_its_own_frames(humaneva_skeleton, smooth_windows):
    """Step i's input is step i − 1's output: decoding 3 frames, then 2 more from the third, matches 5 at once."""
    model = build(humaneva_skeleton).eval()
    seed = smooth_windows(2, 5, 42)
    h_x = model.vae.encode_x(seed)
    z = torch.randn(2, SMALL["nz"])
    with torch.no_grad():
        five = model.vae.decode(h_x, seed[:, -1], z, 5)
        first = model.vae.decode(h_x, seed[:, -1], z, 1)
    torch.testing.assert_close(five[:, :1], first)
    assert five.shape == (2, 5, 42)


def test_the_decoder_is_the_gru_cell_on_hidden_latent_and_previous_frame(humaneva_skeleton, smooth_windows):
    """The decoder's written-out cell (the fixed part of its input projected once) against ``nn.GRUCell``
    called on [h_x, z, previous frame] at every step, the authors' loop."""
    model = build(humaneva_skeleton).double().eval()
    seed = smooth_windows(3, 5, 42).double()
    vae = model.vae
    h_x, z = vae.encode_x(seed), torch.randn(3, SMALL["nz"], dtype=torch.float64)
    state, frame, frames = vae.drnn_mlp(h_x), seed[:, -1], []
    for _ in range(4):
        state = vae.d_rnn(torch.cat([h_x, z, frame], dim=1), state)
        frame = vae.head(vae.d_mlp(state))
        frames.append(frame)
    torch.testing.assert_close(vae.decode(h_x, seed[:, -1], z, 4), torch.stack(frames, 1))


# --- sampling ------------------------------------------------------------------------------------


@pytest.mark.parametrize("stage", ["vae", "dlow"])
def test_sampling_is_seeded_and_shaped(stage, humaneva_skeleton, smooth_windows):
    model = build(humaneva_skeleton, stage=stage).eval()
    seed = smooth_windows(3, 6, 42)
    draws = [model.sample(seed, 7, 5, generator=torch.Generator().manual_seed(s)) for s in (0, 0, 1)]
    assert draws[0].shape == (3, 5, 7, 42)
    torch.testing.assert_close(draws[0], draws[1], rtol=0, atol=0)
    assert not torch.allclose(draws[0], draws[2])
    spread = (draws[0] - draws[0].mean(1, keepdim=True)).abs().amax((2, 3))  # (B, K)
    assert bool((spread > 0).all())  # the K futures differ


def test_stage1_samples_are_prior_draws_and_stage2_samples_one_eps_per_seed(humaneva_skeleton, smooth_windows):
    seed = smooth_windows(2, 6, 42)
    vae = build(humaneva_skeleton).eval()
    z = torch.randn(2, 4, SMALL["nz"], generator=torch.Generator().manual_seed(5))
    expected = torch.stack([vae.vae.decode(vae.vae.encode_x(seed), seed[:, -1], z[:, k], 3) for k in range(4)], 1)
    torch.testing.assert_close(vae.sample(seed, 3, 4, generator=torch.Generator().manual_seed(5)), expected)

    dlow = build(humaneva_skeleton, stage="dlow").eval()
    eps = torch.randn(2, 1, SMALL["nz"], generator=torch.Generator().manual_seed(5))
    a, b = dlow.mapping(seed)
    h_x = dlow.vae.encode_x(seed)
    expected = torch.stack([dlow.vae.decode(h_x, seed[:, -1], (a * eps + b)[:, k], 3) for k in range(5)], 1)
    torch.testing.assert_close(dlow.sample(seed, 3, 5, generator=torch.Generator().manual_seed(5)), expected)
    # fewer futures (a cheaper validation) are the first of the mapping's latents, with the same ε
    torch.testing.assert_close(dlow.sample(seed, 3, 2, generator=torch.Generator().manual_seed(5)), expected[:, :2])
    with pytest.raises(InputError, match="samples=5 futures, not 7"):
        dlow.sample(seed, 3, 7)


@pytest.mark.parametrize("stage", ["vae", "dlow"])
def test_sampling_decodes_all_futures_in_one_batched_pass(stage, humaneva_skeleton, smooth_windows, monkeypatch):
    model = build(humaneva_skeleton, stage=stage).eval()
    calls = []
    decode = model.vae.decode
    monkeypatch.setattr(model.vae, "decode", lambda h, last, z, n: calls.append(z.shape) or decode(h, last, z, n))
    model.sample(smooth_windows(4, 6, 42), 3, 5)
    assert calls == [torch.Size([20, SMALL["nz"]])]  # B·K rows, once


def test_predict_is_the_noise_free_future(humaneva_skeleton, smooth_windows):
    seed = smooth_windows(2, 6, 42)
    vae = build(humaneva_skeleton).eval()
    h_x = vae.vae.encode_x(seed)
    torch.testing.assert_close(vae.predict(seed, 4), vae.vae.decode(h_x, seed[:, -1], torch.zeros(2, SMALL["nz"]), 4))
    dlow = build(humaneva_skeleton, stage="dlow").eval()
    _, b = dlow.mapping(seed)
    torch.testing.assert_close(dlow.predict(seed, 4), dlow.vae.decode(dlow.vae.encode_x(seed), seed[:, -1], b[:, 0], 4))


# --- stage 2: the frozen VAE ------------------------------------------------------------------------


def test_stage2_trains_the_mapping_only_through_the_frozen_decoder(humaneva_skeleton, smooth_windows):
    model = build(humaneva_skeleton, stage="dlow").train()
    assert not model.vae.training and model.mapping.training  # the VAE stays in evaluation mode
    assert not any(p.requires_grad for p in model.vae.parameters())
    window = smooth_windows(3, 10, 42)
    out = model(window[:, :4], window[:, 4:])
    out.extra_loss.backward()
    assert all(p.grad is None for p in model.vae.parameters())
    assert all(p.grad is not None and p.grad.abs().sum() > 0 for p in model.mapping.parameters())
    assert set(model.loss_terms) == {"kl", "diversity", "recon"}
    # the prediction returned is the future closest to the target among the K
    with torch.no_grad():
        torch.manual_seed(3)
        out = model(window[:, :4], window[:, 4:])
        torch.manual_seed(3)
        a, b = model.mapping(window[:, :4])
        eps = torch.randn_like(b[:, :1])
        preds = model._decode_latents(model.vae.encode_x(window[:, :4]), window[:, 3], a * eps + b, 6)
    best = (preds - window[:, None, 4:]).square().sum((2, 3)).argmin(1)
    torch.testing.assert_close(out.pred, preds[torch.arange(3), best])


def test_load_vae_takes_a_stage1_model_and_refuses_others(humaneva_skeleton, h36m17_skeleton):
    stage1, stage2 = build(humaneva_skeleton), build(humaneva_skeleton, stage="dlow")
    with torch.no_grad():
        for p in stage1.parameters():
            p.add_(1.0)
    stage2.load_vae(stage1.state_dict(), source="vae.pt")
    for (name, mine), theirs in zip(stage2.vae.state_dict().items(), stage1.vae.state_dict().values(), strict=True):
        torch.testing.assert_close(mine, theirs, msg=name)
    stage2.load_vae(stage1.vae.state_dict())  # the bare VAE too
    assert not any(p.requires_grad for p in stage2.vae.parameters())  # still frozen
    with pytest.raises(InputError, match=r"vae.pt: not a DLow VAE .*missing \['d_rnn.bias_hh'"):
        stage2.load_vae({k: v for k, v in stage1.state_dict().items() if "d_rnn.bias_hh" not in k}, source="vae.pt")
    with pytest.raises(
        InputError, match=r"other.pt: vae.x_rnn.weight_ih_l0 has shape \(30, 48\), this model needs \(30, 42\)"
    ):
        stage2.load_vae(build(h36m17_skeleton).state_dict(), source="other.pt")


# --- training ------------------------------------------------------------------------------------


def test_a_few_training_steps_lower_both_losses(humaneva_skeleton, smooth_windows):
    window = smooth_windows(16, 20, 42)
    seed, target = window[:, :5], window[:, 5:]

    def fixed_loss(model) -> float:  # the same noise before and after: a deterministic comparison
        torch.manual_seed(99)
        with torch.no_grad():
            return float(model(seed, target).extra_loss)

    def train(model, steps: int, lr: float) -> tuple[float, float]:
        before = fixed_loss(model)
        opt = torch.optim.Adam([p for p in model.parameters() if p.requires_grad], lr=lr)
        torch.manual_seed(0)
        for _ in range(steps):
            loss = model(seed, target).extra_loss
            opt.zero_grad()
            loss.backward()
            opt.step()
        return before, fixed_loss(model)

    stage1 = build(humaneva_skeleton).train()
    before, after = train(stage1, 40, 3e-3)
    assert after < 0.7 * before, (before, after)
    stage2 = build(humaneva_skeleton, stage="dlow").train()
    stage2.load_vae(stage1.state_dict())
    before, after = train(stage2, 40, 3e-3)
    assert after < before, (before, after)


# --- the SPL in place of d_out ---------------------------------------------------------------------


def test_the_spl_reads_each_joints_parent_and_the_roots_children_only_the_hidden_state(humaneva_skeleton):
    """Jacobian of one decoder step's output (the head) w.r.t. the joint predictions it reads, the hidden state
    fixed: joint j depends directly on exactly its parent among the 14 kept joints (none for the thorax and
    hips, whose parent is the dropped root), and through them on its ancestors only."""
    model = build(humaneva_skeleton, head="spl").double()
    head = model.vae.head
    assert isinstance(head, SPLHead) and head.context_size == SMALL["mlp_out"]
    parents = [p - 1 for p in humaneva_skeleton.parents[1:]]  # kept joint k is joint k + 1; −1: the root
    context = torch.randn(SMALL["mlp_out"], dtype=torch.float64)
    given = torch.randn(42, dtype=torch.float64)
    jacobian = torch.autograd.functional.jacobian(lambda g: head(context, joint_inputs=g), given)
    direct = jacobian.view(14, 3, 14, 3).abs().sum((1, 3)) > 0  # (joint out, joint read)
    expected = torch.zeros(14, 14, dtype=torch.bool)
    for k, p in enumerate(parents):
        if p >= 0:
            expected[k, p] = True
    assert torch.equal(direct, expected)
    # through the chain: joint k's output moves with the output bias of exactly its ancestors and itself
    out = head(context).view(14, 3)
    for k in range(14):
        ancestors, p = {k}, parents[k]
        while p >= 0:
            ancestors.add(p)
            p = parents[p]
        grad = torch.autograd.grad(out[k].sum(), head.output_bias, retain_graph=True)[0]  # processing order
        moved = {j for j in range(14) if grad[head._position[j]].abs().sum() > 0}
        assert moved == ancestors, k


def _make_rigid(head: SPLHead, offsets: torch.Tensor) -> None:
    """Set each joint MLP to output its parent's position plus a fixed offset (the roots' children: the offset):
    relu(p) − relu(−p) = p through 6 hidden units, the context ignored."""
    with torch.no_grad():
        for p in head.parameters():
            p.zero_()
        eye = torch.eye(3, dtype=head.output_weight.dtype)
        for group in head._groups:
            if group.width:
                head.input_weights[group.weight][:, :, :3] = eye
                head.input_weights[group.weight][:, :, 3:6] = -eye
        head.output_weight[:, :3] = eye
        head.output_weight[:, 3:6] = -eye
        for k in range(head.num_joints):
            head.output_bias[head._position[k]] = offsets[k]


def test_an_spl_of_fixed_offsets_predicts_rigid_bodies_for_every_latent(humaneva_skeleton, smooth_windows):
    """The SPL decodes every sample and frame along the tree: with joint MLPs that place each joint at a fixed
    offset from its parent, every future the sampler draws has the same bone lengths (spread 0), where the plain
    output layer's bones stretch from sample to sample and frame to frame."""
    seed = smooth_windows(2, 6, 42)
    offsets = torch.randn(14, 3, generator=torch.Generator().manual_seed(0)) * 0.2
    rigid = build(humaneva_skeleton, head="spl").eval()
    _make_rigid(rigid.vae.head, offsets)
    plain = build(humaneva_skeleton).eval()

    def spread(model) -> torch.Tensor:
        futures = model.sample(seed, 10, 5, generator=torch.Generator().manual_seed(1))  # (B, K, T, 42)
        joints = futures.unflatten(-1, (14, 3))
        with_root = torch.cat([torch.zeros_like(joints[..., :1, :]), joints], dim=-2)  # the root back, at 0
        return bone_length_spread(with_root, humaneva_skeleton.parents, dims=(1, 2))  # (B,) over samples, frames

    assert float(spread(rigid).max()) < 1e-6
    assert float(spread(plain).min()) > 1e-3
