"""The one interface every motion model follows, and the recurrent unrolling the backbones share.

All tensors are flat normalized features ``(B, T, N)``, ``N = K·M`` (K major joints, M values a joint).
Stochastic models (``stochastic = True``) draw ``K`` futures a seed with :meth:`MotionModel.sample`,
``(B, K, T, N)``; a deterministic model answers ``sample`` with its one prediction (K = 1).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from enum import StrEnum
from typing import TYPE_CHECKING, ClassVar, NamedTuple

import torch
from torch import nn

from posecast.errors import InputError
from posecast.models.options import Options, positive
from posecast.skeleton import REPRESENTATIONS, Skeleton

if TYPE_CHECKING:
    from posecast.models.heads.registry import HeadSpec

__all__ = [
    "MotionModel",
    "load_checked",
    "ModelOutput",
    "Cell",
    "RecurrentConfig",
    "unroll",
    "make_cell",
    "parameter_count",
    "check_finite_weights",
    "standard_normal",
]


class ModelOutput(NamedTuple):
    """What ``MotionModel.forward`` returns: the loss compares ``pred`` with ``target`` and adds ``extra_loss``."""

    pred: torch.Tensor  # (B, T, N)
    target: torch.Tensor  # (B, T, N), the frames ``pred`` predicts
    extra_loss: torch.Tensor  # () model-specific term (QuaterNet's norm penalty), else 0


def load_checked(
    module: nn.Module, state: Mapping[str, torch.Tensor], *, source: str, what: str, prefix: str = ""
) -> None:
    """Load ``state`` into ``module`` after checking it holds exactly the module's tensors in the module's shapes: a
    missing or unknown key or another shape is an :class:`InputError` naming ``source`` (``what`` says what the
    weights should have been; ``prefix`` is put before a tensor's name, e.g. ``"vae."`` for a submodule)."""
    own = module.state_dict()
    missing, extra = sorted(set(own) - set(state)), sorted(set(state) - set(own))
    if missing or extra:
        raise InputError(
            f"{source}: not {what} ({len(missing)} tensors missing {missing[:3]}, {len(extra)} unknown {extra[:3]})"
        )
    for name, tensor in own.items():
        if state[name].shape != tensor.shape:
            raise InputError(
                f"{source}: {prefix}{name} has shape {tuple(state[name].shape)}, this model needs {tuple(tensor.shape)}"
            )
    module.load_state_dict(state)


class MotionModel(nn.Module):
    """Base class: ``forward`` for training (the model's own teacher-forcing rule), ``predict`` for test.

    Subclasses set ``default_loss`` (a key of ``posecast.training.losses.LOSSES``) so the trainer
    can choose the paper's objective without knowing the model's name; given its ``head``, the base
    takes the head's (the SPL's per-joint loss, else MSE).
    """

    default_loss: str = "mse"
    #: True: ``sample`` draws different futures for different generator states (a generative model)
    stochastic: ClassVar[bool] = False

    def __init__(self, *, skeleton: Skeleton, rep: str, head: HeadSpec | None = None):
        super().__init__()
        if head is not None:
            self.default_loss = head.loss
        if rep not in REPRESENTATIONS:
            raise InputError(f"unknown representation {rep!r}; expected one of {list(REPRESENTATIONS)}")
        self.skeleton_name = skeleton.name
        self.rep = rep
        self.num_joints = len(skeleton.modelled_joints(rep))  # major joints, or position joints for xyz
        self.joint_size = REPRESENTATIONS[rep]
        self.feature_size = self.num_joints * self.joint_size

    @classmethod
    def check_config(cls, options, *, seed_frames: int) -> None:
        """Refuse, before a run writes anything, a config this model cannot work with (``InputError`` naming
        the key); ``options``: the model's options (``model.<name>``), ``seed_frames``: ``data.seed_frames``."""

    def forward(self, seed: torch.Tensor, target: torch.Tensor) -> ModelOutput:
        """Training pass: seed ``(B, Ts, N)``, target ``(B, Tt, N)`` → predictions and what they must match."""
        raise NotImplementedError

    def predict(self, seed: torch.Tensor, num_frames: int) -> torch.Tensor:
        """Autoregressive test pass: seed ``(B, Ts, N)`` → ``(B, num_frames, N)``, own output fed back."""
        raise NotImplementedError

    @property
    def max_samples(self) -> int | None:
        """The most futures ``sample`` draws for one seed: None for any number, a DLow mapping's K, STARS's 50."""
        return None

    def sample(
        self, seed: torch.Tensor, num_frames: int, num_samples: int, *, generator: torch.Generator | None = None
    ) -> torch.Tensor:
        """``num_samples`` futures of each seed: ``(B, Ts, N)`` → ``(B, K, num_frames, N)``.

        A stochastic model draws all K in one batched pass (B·K rows), its noise only from ``generator``
        (the same generator state gives the same futures; None: torch's default generator). This default,
        for deterministic models, returns the one prediction of :meth:`predict`: K = 1 whatever
        ``num_samples`` asks (a metric over samples then sees one future, APD 0).
        """
        return self.predict(seed, num_frames).unsqueeze(1)  # (B, 1, T, N)

    def start_from(self, state: Mapping[str, torch.Tensor] | None, *, source: str) -> None:
        """Called once at the start of a fresh training run with the weights ``train.init_from`` names (None
        where it names none): by default the whole model starts from them (a fine-tuning run). A model
        trained in stages overrides it (DLow's second stage takes the first stage's VAE). Keys or shapes
        that do not fit are an :class:`InputError` naming ``source``."""
        if state is None:
            return
        load_checked(self, state, source=source, what="weights of this model")

    def on_epoch_end(self) -> None:
        """Called by the trainer after every epoch (QuaterNet decays its teacher-forcing ratio)."""

    def inert_parameters(self) -> frozenset[str]:
        """Names of parameters no output depends on, kept so that the authors' weights load (siMLPe's FC biases,
        which the layer norm after them cancels); the training pass gives them the gradient zero."""
        return frozenset()

    @property
    def is_trainable(self) -> bool:
        """False for models without parameters (zero-velocity): the trainer only evaluates them."""
        return any(p.requires_grad for p in self.parameters())

    def _check(self, seed: torch.Tensor, target: torch.Tensor | None = None) -> None:
        for name, x in (("seed", seed), ("target", target)):
            if x is None:
                continue
            if x.dim() != 3 or x.shape[-1] != self.feature_size:
                raise InputError(
                    f"{type(self).__name__}: {name} must be (B, T, {self.feature_size}) "
                    f"({self.num_joints} joints × {self.joint_size} {self.rep}), got {tuple(x.shape)}"
                )
        if seed.shape[1] < 1:
            raise InputError(f"{type(self).__name__}: the seed needs at least one frame, got {tuple(seed.shape)}")
        if target is not None and target.shape[0] != seed.shape[0]:
            raise InputError(
                f"{type(self).__name__}: seed {tuple(seed.shape)} and target {tuple(target.shape)} differ in batch"
            )


#: ``step(inputs (B, L, N), state) -> (pred (B, L, N), raw (B, L, N), state)``: runs L frames and
#: returns, for each, the prediction of the frame after it and the head's raw output.
Step = Callable[[torch.Tensor, object], tuple[torch.Tensor, torch.Tensor, object]]


def unroll(
    step: Step,
    first: torch.Tensor,
    state: object,
    *,
    num_frames: int,
    targets: torch.Tensor | None = None,
    teacher: Sequence[bool] | None = None,
) -> tuple[torch.Tensor, torch.Tensor]:
    """Predict ``num_frames`` frames starting from input ``first`` ``(B, 1, N)`` and a recurrent ``state``.

    The input of step t > 0 is ``targets[:, t − 1]`` where ``teacher[t]`` is true, else the
    prediction of step t − 1 (``teacher`` defaults to all false: the autoregressive test setting).
    Consecutive ground-truth inputs go through ``step`` as one sequence, so full teacher forcing is
    a single cell call. Returns predictions and raw head outputs, both ``(B, num_frames, N)``.
    """
    teacher = [False] * num_frames if teacher is None else list(teacher)
    preds, raws = [], []
    inputs, t = first, 0
    while t < num_frames:
        end = t + 1
        while end < num_frames and teacher[end]:
            end += 1
        if end > t + 1:  # steps t+1 .. end-1 read the ground truth: one call for the whole run
            inputs = torch.cat([inputs, targets[:, t : end - 1]], dim=1)
        pred, raw, state = step(inputs, state)  # (B, end − t, N)
        preds.append(pred)
        raws.append(raw)
        inputs, t = pred[:, -1:], end
    return torch.cat(preds, dim=1), torch.cat(raws, dim=1)


class Cell(StrEnum):
    """The recurrent cell of the RNN backbones."""

    lstm = "lstm"
    gru = "gru"


@dataclass(frozen=True)
class RecurrentConfig(Options):
    """The options every recurrent backbone has: its cell, the cell's units and its depth."""

    cell: Cell = Cell.lstm
    hidden: int = positive(1024)
    num_layers: int = positive(1)


def make_cell(cell: Cell | str, input_size: int, hidden: int, *, num_layers: int = 1) -> nn.RNNBase:
    """A batch-first ``nn.LSTM`` or ``nn.GRU``."""
    kind = {Cell.lstm: nn.LSTM, Cell.gru: nn.GRU}[Cell(cell)]
    return kind(input_size, hidden, num_layers=num_layers, batch_first=True)


def standard_normal(
    shape: Sequence[int], *, like: torch.Tensor, generator: torch.Generator | None = None
) -> torch.Tensor:
    """N(0, 1) noise of ``shape`` with the dtype and device of ``like``, drawn from ``generator``.

    The numbers are drawn on the generator's device (a CPU generator may drive a GPU model: the noise is
    then drawn on the CPU and moved), so a generator state names the same noise on any device.
    """
    device = generator.device if generator is not None else like.device
    noise = torch.randn(tuple(shape), generator=generator, device=device, dtype=like.dtype)
    return noise.to(like.device)


def check_finite_weights(model: nn.Module, *, source: str) -> None:
    """An :class:`InputError` naming the first tensor of ``model`` (weights or buffers) with a NaN or an
    infinity: such weights predict NaN, and every score of them would be NaN."""
    for name, tensor in model.state_dict().items():
        if tensor.is_floating_point() and not bool(torch.isfinite(tensor).all()):
            raise InputError(f"{source}: tensor {name} holds NaN or infinite weights")


def parameter_count(model: nn.Module, *, one_rnn_bias: bool = False) -> int:
    """The number of parameters of ``model``.

    ``one_rnn_bias``: leave out the second bias (``bias_hh_l*``) torch's LSTM/GRU layers carry. The
    authors' TensorFlow cells have one bias vector, so this is the count the SPL authors state
    (RNN-SPL 6,295,303 where torch counts 6,299,399; docs/models/spl.md#parameter-counts).
    """
    total = sum(p.numel() for p in model.parameters())
    if one_rnn_bias:
        total -= sum(
            p.numel()
            for m in model.modules()
            if isinstance(m, nn.RNNBase)
            for name, p in m.named_parameters(recurse=False)
            if name.startswith("bias_hh")
        )
    return total
