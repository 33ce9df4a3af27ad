"""DLow (Yuan & Kitani, *DLow: Diversifying Latent Flows for Diverse Human Motion Prediction*, ECCV 2020;
docs/models/dlow.md): a conditional VAE (stage ``vae``) and, on top of it frozen, a learned sampler of K
latents (stage ``dlow``), on root-relative joint positions (``xyz``, metres, D = 3·V values a frame).

Stage ``vae`` — the CVAE. GRUs of ``rnn`` units read the observation X (h_x, its last state) and the
future Y (h_y); ``e_mlp`` = Linear(2H→300)-tanh-Linear(300→200)-tanh on [h_x, h_y] gives μ and log σ²
(Linear(200→nz) each). The decoder GRU cell (input D + nz + H) starts from ``drnn_mlp(h_x)``
(128→300→200→128, tanh after each layer) and at step i reads [h_x, z, previous frame] (the last observed
frame at i = 0, its own output after); ``d_mlp`` (128→300→200, tanh) and the output layer ``d_out``
(Linear(200→D), the ``linear`` head) give **the frame itself**, not an offset (unlike posecast's other
backbones: the authors' design). Training draws z = μ + ε·σ; ``forward`` returns the authors' loss

    L_vae = [Σ(Ŷ − Y)² + λ_v·Σ(X_{last} − Ŷ_0)² + β·KL(N(μ, σ²) ‖ N(0, I))] / B

(sums over frames and values; λ_v 1000; β 0.01 HumanEva-I, 0.1 Human3.6M). Evaluated in ``eval`` mode,
``forward`` decodes z = μ (the VAE judged on its own reconstructions, as the authors' ``VAE.forward``).
**Futures from a stage-1 model** (``sample``) draw z ~ N(0, I) K times — the authors' ``sample_prior``,
what their evaluation of the VAE row does: μ needs the future, which a forecast does not have.
717,174 parameters on HumanEva-I (D = 42), 725,292 on Human3.6M (D = 48).

Stage ``dlow`` — the mapping (the authors' ``NFDiag``). A GRU of ``rnn`` units reads X; an MLP
(128→1024→512, tanh) and two heads Linear(512→nz·K) give A_k and b_k; **one** ε ~ N(0, I) per observation
gives the K latents z_k = A_k ⊙ ε + b_k, decoded by the frozen VAE (``requires_grad=False``; gradients flow
through its decoder into z). ``forward`` returns

    L_dlow = λ_kl·KL(N(b_k, diag A_k²) ‖ N(0, I)) (summed over nz, mean over the B·K latents)
           + λ_j · mean_b mean_{k<l} exp(−‖Ŷ_k − Ŷ_l‖² / s)   (λ_j 50, s 20 HumanEva-I; 25, 100 Human3.6M)
           + λ_recon · mean_b min_k Σ(Ŷ_k − Y)²                 (λ_recon 2)

7,289,344 mapping parameters on HumanEva-I, 7,291,648 on Human3.6M. ``load_vae`` puts a stage-1 model's
weights into the frozen VAE. ``sample``: one ε a seed, its K latents decoded in one batched pass of B·K rows.

**The SPL variant** (``head: spl``, ``spl.variant: sparse``): the head replaces ``d_out`` at every decoder
step; joint j's 3 values come from a small MLP on [d_mlp's output, its parent's predicted values], joints
whose parent is the dropped root (thorax and hips on HumanEva-I) reading only the hidden state; the tree is
``Skeleton.modelled_parents("xyz")``. The output stays one (B, D) frame, fed back as before. Why there: the
decoder emits absolute joint positions frame by frame, and a diverse latent moves every joint at once; a
plain ``d_out`` lets a sample place a wrist independently of its elbow, so bones stretch between samples and
frames. Reading the parent's position lets each joint be placed relative to it — the kinematic prior the
SPL brings — without changing anything else (encoders, latent, losses). Any registered head fits in place of
``d_out``; ``linear`` is the authors' (name it: a model config's default head is ``spl``).

Predictions without noise (``predict``): stage ``vae`` decodes z = 0 (the prior's mean); stage ``dlow`` the
first latent at ε = 0 (z = b_1). The authors train in float64; posecast in the input's dtype (float32 changes
nothing the protocol prints, docs/models/dlow.md).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from enum import StrEnum

import torch
import torch.nn.functional as F
from torch import nn

from posecast.errors import InputError
from posecast.models.base import ModelOutput, MotionModel, load_checked, standard_normal
from posecast.models.heads import HeadSpec, build_head
from posecast.models.options import Options, non_negative, positive
from posecast.models.registry import register_model
from posecast.skeleton import Skeleton

__all__ = ["DLow", "DLowConfig", "DLowStage", "vae_loss", "dlow_loss", "diversity_loss"]


class DLowStage(StrEnum):
    vae = "vae"  # stage 1: train the conditional VAE
    dlow = "dlow"  # stage 2: train the mapping on the frozen VAE


@dataclass(frozen=True)
class DLowConfig(Options):
    """stage: which of the two trainings (``vae`` | ``dlow``); nz: latent size; rnn: GRU units of every
    encoder and of the decoder; mlp, mlp_out: the VAE MLPs' two layers (300, 200); beta: the KL weight β;
    first_frame: λ_v, the weight of the first predicted frame's distance to the last observed one;
    samples: K, the mapping's latents; map_mlp, map_mlp_out: its MLP (1024, 512); lambda_kl, lambda_j,
    scale, lambda_recon: the mapping's loss weights λ_kl, λ_j, its distance scale s, and λ_recon.
    Defaults: the authors' HumanEva-I configuration (``cfg/humaneva_nsamp50.yml``)."""

    stage: DLowStage = DLowStage.vae
    nz: int = positive(128)
    rnn: int = positive(128)
    mlp: int = positive(300)
    mlp_out: int = positive(200)
    beta: float = non_negative(0.01)
    first_frame: float = non_negative(1000.0)
    samples: int = positive(50)
    map_mlp: int = positive(1024)
    map_mlp_out: int = positive(512)
    lambda_kl: float = non_negative(1.0)
    lambda_j: float = non_negative(50.0)
    scale: float = positive(20.0)
    lambda_recon: float = non_negative(2.0)


def _mlp(*sizes: int) -> nn.Sequential:
    """Linear layers of ``sizes``, each followed by tanh (the authors' ``MLP``, the last layer too)."""
    layers: list[nn.Module] = []
    for a, b in zip(sizes[:-1], sizes[1:], strict=True):
        layers += [nn.Linear(a, b), nn.Tanh()]
    return nn.Sequential(*layers)


class CVAE(nn.Module):
    """The stage-1 network (module docstring); ``head`` is ``d_out`` (or the SPL in its place)."""

    def __init__(self, options: DLowConfig, *, features: int, head: nn.Module):
        super().__init__()
        hidden = options.rnn
        self.x_rnn = nn.GRU(features, hidden, batch_first=True)
        self.e_rnn = nn.GRU(features, hidden, batch_first=True)
        self.e_mlp = _mlp(2 * hidden, options.mlp, options.mlp_out)
        self.e_mu = nn.Linear(options.mlp_out, options.nz)
        self.e_logvar = nn.Linear(options.mlp_out, options.nz)
        self.drnn_mlp = _mlp(hidden, options.mlp, options.mlp_out, hidden)
        self.d_rnn = nn.GRUCell(hidden + options.nz + features, hidden)  # input [h_x, z, previous frame]
        self.d_mlp = _mlp(hidden, options.mlp, options.mlp_out)
        self.head = head

    def encode_x(self, seed: torch.Tensor) -> torch.Tensor:
        """``(B, Ts, D)`` → h_x ``(B, H)``: the GRU's last state."""
        return self.x_rnn(seed)[1][0]

    def encode(self, h_x: torch.Tensor, target: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """h_x ``(B, H)`` and the future ``(B, T, D)`` → μ, log σ² ``(B, nz)``."""
        h_y = self.e_rnn(target)[1][0]  # (B, H)
        h = self.e_mlp(torch.cat([h_x, h_y], dim=1))  # (B, 200)
        return self.e_mu(h), self.e_logvar(h)

    def decode(self, h_x: torch.Tensor, last: torch.Tensor, z: torch.Tensor, num_frames: int) -> torch.Tensor:
        """h_x ``(R, H)``, the last observed frame ``(R, D)``, latents ``(R, nz)`` → ``(R, num_frames, D)``.

        The GRU cell's input is [h_x, z, previous frame]; the first two are the same at every step, so their
        part of the input projection is computed once and each step multiplies only the frame's D columns
        (the cell's arithmetic written out; the same numbers as ``nn.GRUCell``, a third fewer operations).
        """
        cell, fixed = self.d_rnn, h_x.shape[1] + z.shape[1]
        state = self.drnn_mlp(h_x)  # (R, H)
        gates_in = F.linear(torch.cat([h_x, z], dim=1), cell.weight_ih[:, :fixed], cell.bias_ih)  # (R, 3H)
        frame_weight = cell.weight_ih[:, fixed:]  # (3H, D)
        frames, frame = [], last
        for _ in range(num_frames):  # autoregressive: each step reads the frame before
            state = _gru_step(gates_in + frame @ frame_weight.T, state, cell)
            frame = self.head(self.d_mlp(state))  # (R, D): the frame itself
            frames.append(frame)
        return torch.stack(frames, dim=1)


def _gru_step(gates_in: torch.Tensor, state: torch.Tensor, cell: nn.GRUCell) -> torch.Tensor:
    """``nn.GRUCell`` given its input projection ``gates_in`` ``(R, 3H)`` (bias included): r, z, n gates."""
    gates_h = F.linear(state, cell.weight_hh, cell.bias_hh)  # (R, 3H)
    r_in, z_in, n_in = gates_in.chunk(3, dim=1)
    r_h, z_h, n_h = gates_h.chunk(3, dim=1)
    reset, update = torch.sigmoid(r_in + r_h), torch.sigmoid(z_in + z_h)
    candidate = torch.tanh(n_in + reset * n_h)
    return candidate + update * (state - candidate)  # (1 − u)·n + u·h


class LatentMapping(nn.Module):
    """The stage-2 network ``NFDiag``: observation → (A, b) of K latents."""

    def __init__(self, options: DLowConfig, *, features: int):
        super().__init__()
        self.samples, self.nz = options.samples, options.nz
        self.x_rnn = nn.GRU(features, options.rnn, batch_first=True)
        self.mlp = _mlp(options.rnn, options.map_mlp, options.map_mlp_out)
        self.head_A = nn.Linear(options.map_mlp_out, options.nz * options.samples)
        self.head_b = nn.Linear(options.map_mlp_out, options.nz * options.samples)

    def forward(self, seed: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """``(B, Ts, D)`` → A, b ``(B, K, nz)``."""
        h = self.mlp(self.x_rnn(seed)[1][0])  # (B, 512)
        shape = (seed.shape[0], self.samples, self.nz)
        return self.head_A(h).view(shape), self.head_b(h).view(shape)


def _kl_standard(mu: torch.Tensor, logvar: torch.Tensor) -> torch.Tensor:
    """Σ over every entry of KL(N(μ, σ²) ‖ N(0, 1)) = −½ Σ (1 + log σ² − μ² − σ²)."""
    return -0.5 * torch.sum(1 + logvar - mu.square() - logvar.exp())


def vae_loss(
    pred: torch.Tensor,
    target: torch.Tensor,
    *,
    last: torch.Tensor,
    mu: torch.Tensor,
    logvar: torch.Tensor,
    beta: float,
    first_frame: float,
) -> tuple[torch.Tensor, dict[str, torch.Tensor]]:
    """The stage-1 objective: ``pred``, ``target`` ``(B, T, D)``, ``last`` the last observed frame ``(B, D)``;
    sums over frames and values, divided by the batch. Returns the total and its terms."""
    batch = target.shape[0]
    mse = (pred - target).square().sum() / batch
    first = (last - pred[:, 0]).square().sum() / batch
    kl = _kl_standard(mu, logvar) / batch
    return mse + first_frame * first + beta * kl, {"mse": mse, "first_frame": first, "kl": kl}


def diversity_loss(preds: torch.Tensor, *, scale: float) -> torch.Tensor:
    """``(B, K, T, D)`` → mean over observations of the mean over pairs k < l of exp(−d²_kl / s),
    d²_kl the squared distance of the two flattened futures (DLow's diversity-promoting term)."""
    flat = preds.flatten(2)  # (B, K, T·D)
    sq = flat.square().sum(-1)  # (B, K)
    d2 = (sq[:, :, None] + sq[:, None, :] - 2 * flat @ flat.transpose(1, 2)).clamp_min(0)  # (B, K, K)
    k = flat.shape[1]
    upper = torch.triu(torch.ones(k, k, dtype=torch.bool, device=flat.device), diagonal=1)
    return torch.exp(-d2[:, upper] / scale).mean()  # (B, K(K−1)/2) pairs, then all observations


def dlow_loss(
    preds: torch.Tensor,
    target: torch.Tensor,
    *,
    a: torch.Tensor,
    b: torch.Tensor,
    lambda_kl: float,
    lambda_j: float,
    scale: float,
    lambda_recon: float,
) -> tuple[torch.Tensor, dict[str, torch.Tensor]]:
    """The stage-2 objective: ``preds`` ``(B, K, T, D)``, ``target`` ``(B, T, D)``, ``a``, ``b`` ``(B, K, nz)``."""
    kl = _kl_standard(b, torch.log(a.square())) / (a.shape[0] * a.shape[1])  # per latent
    diversity = diversity_loss(preds, scale=scale)
    recon = (preds - target[:, None]).square().sum((2, 3)).min(dim=1).values.mean()  # best of K, mean over B
    total = lambda_kl * kl + lambda_j * diversity + lambda_recon * recon
    return total, {"kl": kl, "diversity": diversity, "recon": recon}


@register_model(
    "dlow",
    options=DLowConfig,
    representations=("xyz",),
    tiny={"nz": 4, "rnn": 6, "mlp": 8, "mlp_out": 5, "samples": 3, "map_mlp": 8, "map_mlp_out": 6},
)
class DLow(MotionModel):
    stochastic = True
    default_loss = "none"  # the objective is the model's own (extra_loss)

    def __init__(self, options: DLowConfig, *, head: HeadSpec, skeleton: Skeleton, rep: str):
        super().__init__(skeleton=skeleton, rep=rep, head=head)
        self.default_loss = "none"  # not the head's: both stages return their whole objective
        self.options = options
        self.stage = DLowStage(options.stage)
        d_out = build_head(head, context_size=options.mlp_out, skeleton=skeleton, rep=rep)
        self.vae = CVAE(options, features=self.feature_size, head=d_out)
        self.mapping = LatentMapping(options, features=self.feature_size) if self.stage == DLowStage.dlow else None
        if self.mapping is not None:
            self.vae.requires_grad_(False)  # stage 2 trains the mapping only
        self.loss_terms: dict[str, float] = {}

    def train(self, mode: bool = True) -> DLow:
        super().train(mode)
        if self.mapping is not None:
            self.vae.eval()  # frozen: stage 2 decodes with the stage-1 network as evaluated
        return self

    def load_vae(self, state: Mapping[str, torch.Tensor], *, source: str = "state dict") -> None:
        """Load a stage-1 model's weights into the VAE: the ``state_dict()`` of a ``dlow`` model (either stage:
        its ``vae.*`` keys) or of its ``vae`` alone. A missing or unexpected key or a shape that differs is an
        :class:`InputError` naming ``source``."""
        vae = {k.removeprefix("vae."): v for k, v in state.items() if k.startswith("vae.")} or dict(state)
        load_checked(self.vae, vae, source=source, what="a DLow VAE of this configuration", prefix="vae.")

    def start_from(self, state: Mapping[str, torch.Tensor] | None, *, source: str) -> None:
        """The start of a fresh run (``train.init_from``): stage ``dlow`` needs the trained VAE of stage 1 (a
        ``dlow`` checkpoint's ``vae.*`` weights, :meth:`load_vae`); stage ``vae`` starts from whole weights,
        if any (:meth:`MotionModel.start_from`)."""
        if self.mapping is None:
            return super().start_from(state, source=source)
        if state is None:
            raise InputError(
                "model.dlow.stage=dlow trains the mapping on a trained VAE: name the stage-1 run with "
                "train.init_from=RUN (a run folder or checkpoint of model.dlow.stage=vae)"
            )
        self.load_vae(state, source=source)

    # --- training ---------------------------------------------------------------------------------
    def forward(self, seed: torch.Tensor, target: torch.Tensor) -> ModelOutput:
        """Stage ``vae``: the reconstruction and L_vae. Stage ``dlow``: the future closest to the target
        among the K (what the reconstruction term pulls) and L_dlow. The noise comes from torch's RNG."""
        self._check(seed, target)
        h_x = self.vae.encode_x(seed)  # (B, H)
        last, frames = seed[:, -1], target.shape[1]
        if self.mapping is None:
            mu, logvar = self.vae.encode(h_x, target)
            z = mu + torch.randn_like(mu) * (0.5 * logvar).exp() if self.training else mu
            pred = self.vae.decode(h_x, last, z, frames)  # (B, T, D)
            o = self.options
            loss, terms = vae_loss(
                pred, target, last=last, mu=mu, logvar=logvar, beta=o.beta, first_frame=o.first_frame
            )
        else:
            a, b = self.mapping(seed)  # (B, K, nz)
            eps = torch.randn_like(b[:, :1])  # (B, 1, nz): one ε an observation
            preds = self._decode_latents(h_x, last, a * eps + b, frames)  # (B, K, T, D)
            o = self.options
            loss, terms = dlow_loss(
                preds,
                target,
                a=a,
                b=b,
                lambda_kl=o.lambda_kl,
                lambda_j=o.lambda_j,
                scale=o.scale,
                lambda_recon=o.lambda_recon,
            )
            best = (preds - target[:, None]).detach().square().sum((2, 3)).argmin(dim=1)  # (B,)
            pred = preds[torch.arange(preds.shape[0], device=preds.device), best]
        self.loss_terms = {name: float(value.detach()) for name, value in terms.items()}
        return ModelOutput(pred, target, loss)

    def _decode_latents(self, h_x: torch.Tensor, last: torch.Tensor, z: torch.Tensor, frames: int) -> torch.Tensor:
        """h_x ``(B, H)``, last ``(B, D)``, z ``(B, K, nz)`` → ``(B, K, T, D)``: one decoder pass of B·K rows."""
        batch, k = z.shape[:2]
        rows = self.vae.decode(
            h_x.repeat_interleave(k, dim=0), last.repeat_interleave(k, dim=0), z.flatten(0, 1), frames
        )  # (B·K, T, D), window-major
        return rows.view(batch, k, frames, -1)

    # --- forecasting ------------------------------------------------------------------------------
    def _latents(self, seed: torch.Tensor, eps: torch.Tensor) -> torch.Tensor:
        """The latents ``(B, K, nz)`` of noise ``eps``: stage ``vae`` ``(B, K, nz)`` prior draws as they are,
        stage ``dlow`` one ``(B, 1, nz)`` ε an observation through the mapping."""
        if self.mapping is None:
            return eps
        a, b = self.mapping(seed)
        return a * eps + b

    @property
    def max_samples(self) -> int | None:
        return None if self.mapping is None else self.options.samples  # the mapping's K latents

    @torch.no_grad()
    def sample(
        self, seed: torch.Tensor, num_frames: int, num_samples: int, *, generator: torch.Generator | None = None
    ) -> torch.Tensor:
        """``(B, Ts, D)`` → ``(B, K, num_frames, D)``. Stage ``vae``: K prior draws z ~ N(0, I) a seed;
        stage ``dlow``: one ε a seed and the first ``num_samples`` of the mapping's ``samples`` latents (a cheaper
        validation draws fewer; more than the mapping has is refused)."""
        self._check(seed)
        nz, batch = self.options.nz, seed.shape[0]
        if self.mapping is not None and num_samples > self.options.samples:
            raise InputError(
                f"DLow's mapping draws model.dlow.samples={self.options.samples} futures, not {num_samples}"
            )
        shape = (batch, num_samples if self.mapping is None else 1, nz)
        z = self._latents(seed, standard_normal(shape, like=seed, generator=generator))[:, :num_samples]  # (B, K, nz)
        return self._decode_latents(self.vae.encode_x(seed), seed[:, -1], z, num_frames)

    @torch.no_grad()
    def predict(self, seed: torch.Tensor, num_frames: int) -> torch.Tensor:
        """The noise-free future: z = 0 (stage ``vae``), or the first latent at ε = 0, z = b_1 (``dlow``)."""
        self._check(seed)
        z = self._latents(seed, seed.new_zeros(seed.shape[0], 1, self.options.nz))[:, :1]  # (B, 1, nz)
        return self._decode_latents(self.vae.encode_x(seed), seed[:, -1], z, num_frames)[:, 0]
