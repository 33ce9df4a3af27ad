"""``nn.Dropout`` with torch's own masks, drawn faster on a CPU where torch draws them one by one.

On a CPU, ``nn.Dropout`` draws its mask with ``bernoulli_(1 - p)``. Where torch does that with its own generator
(on the development CPU, an AMD EPYC, with torch 2.13), every element takes one float64 uniform from the generator
and is kept if the uniform is below ``1 - p``: the draws of ``torch.rand(..., dtype=float64) < 1 - p``, in the
same order, which torch makes about 30% faster. :class:`Dropout` draws its masks that way where the two agree
(checked once a process, on generators of its own: :func:`same_masks`); elsewhere, on other devices and for
non-contiguous inputs it is ``nn.Dropout``. The same masks everywhere, so the same outputs, gradients and
fixed-seed loss curves. LTD's and HisRepItself's training steps spent a fifth to a quarter of their CPU on
masks (benchmarks/RESULTS.md).
"""

from __future__ import annotations

import functools

import torch
from torch import nn

__all__ = ["Dropout", "same_masks"]

_PROBE = 1 << 16  # elements the check draws: more than any parallel grain of torch's CPU kernels


class Dropout(nn.Dropout):
    def forward(self, x: torch.Tensor) -> torch.Tensor:
        fast = self.training and 0.0 < self.p < 1.0 and not self.inplace and x.device.type == "cpu"
        if not (fast and x.dtype.is_floating_point and x.is_contiguous() and same_masks()):
            return super().forward(x)
        keep = 1.0 - self.p
        # the mask F.dropout draws (bernoulli_ of 1 - p, divided by 1 - p), applied as it applies it
        mask = (torch.rand(x.shape, dtype=torch.float64) < keep).to(x.dtype).div_(keep)
        return x * mask


@functools.cache
def same_masks() -> bool:
    """Whether ``bernoulli_(q)`` on a CPU tensor draws ``torch.rand(float64) < q`` here: the same values, and the
    generator left in the same state."""
    drawn_by, uniform_by = torch.Generator().manual_seed(0), torch.Generator().manual_seed(0)
    drawn = torch.empty(_PROBE).bernoulli_(0.5, generator=drawn_by)
    uniform = torch.rand(_PROBE, dtype=torch.float64, generator=uniform_by)
    return torch.equal(drawn, (uniform < 0.5).float()) and torch.equal(drawn_by.get_state(), uniform_by.get_state())
