"""An exponential moving average of a model's weights (HumanMAC's EMA, a generic ``train.ema`` option).

After every optimiser step, ``update`` folds the model's weights into the average:

    w̄ ← decay · w̄ + (1 − decay) · w          (a plain copy w̄ ← w for the first ``start`` updates)

HumanMAC (docs/models/humanmac.md): decay 0.995, copies for the first 2,000 updates, and the average is the
model it validates, evaluates and saves. Parameters are averaged; buffers (BatchNorm's running statistics) are
copied at every update — HumanMAC has none, so this is its rule. The average lives beside the model in a
state dict of its own (``state_dict``: the update count and the averaged tensors), so a checkpoint can hold
both and a resume continues bit for bit; :meth:`applied` swaps it into the model for a while (a validation, a
save) and puts the trained weights back exactly.
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator

import torch
from torch import nn

__all__ = ["WeightAverage"]


class WeightAverage:
    """The running average of ``model``'s weights, starting from its weights now."""

    def __init__(self, model: nn.Module, *, decay: float, start: int = 0):
        if not 0.0 <= decay < 1.0:
            raise ValueError(f"an EMA decay lies in [0, 1), got {decay}")
        self.decay, self.start, self.updates = float(decay), int(start), 0
        self.averaged = {name: t.detach().clone() for name, t in model.state_dict().items()}
        params = {name for name, _ in model.named_parameters()}
        self._params = [name for name in self.averaged if name in params and self.averaged[name].is_floating_point()]
        self._copied = [name for name in self.averaged if name not in self._params]

    @torch.no_grad()
    def update(self, model: nn.Module) -> None:
        """Fold the model's current weights in (call once after every optimiser step)."""
        state = model.state_dict()
        self.updates += 1
        if self.updates <= self.start:  # the warm-up: a plain copy
            for name, tensor in self.averaged.items():
                tensor.copy_(state[name])
            return
        averaged = [self.averaged[name] for name in self._params]
        torch._foreach_mul_(averaged, self.decay)  # decay · w̄ + (1 − decay) · w, all tensors at once
        torch._foreach_add_(averaged, [state[name] for name in self._params], alpha=1.0 - self.decay)
        for name in self._copied:
            self.averaged[name].copy_(state[name])

    def state_dict(self) -> dict:
        return {"updates": self.updates, "weights": {name: t.clone() for name, t in self.averaged.items()}}

    def load_state_dict(self, state: dict) -> None:
        weights = state["weights"]
        if set(weights) != set(self.averaged):
            raise KeyError(f"the averaged weights hold other tensors than the model ({sorted(weights)[:3]}, …)")
        for name, tensor in self.averaged.items():
            if weights[name].shape != tensor.shape:
                raise ValueError(f"averaged {name} has shape {tuple(weights[name].shape)}, not {tuple(tensor.shape)}")
            tensor.copy_(weights[name])
        self.updates = int(state["updates"])

    def weights(self) -> dict[str, torch.Tensor]:
        """The averaged state dict (the tensors themselves: copy before changing them)."""
        return self.averaged

    @contextlib.contextmanager
    def applied(self, model: nn.Module) -> Iterator[nn.Module]:
        """``model`` holding the averaged weights inside the block, its own ones again after it (exactly)."""
        trained = {name: t.detach().clone() for name, t in model.state_dict().items()}
        model.load_state_dict(self.averaged)
        try:
            yield model
        finally:
            model.load_state_dict(trained)
