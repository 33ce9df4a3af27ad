"""siMLPe's stack of blocks ``h ← h + LN(W h + b)`` for training, as one autograd node run in pieces.

Autograd over the 48 blocks records five nodes a block, keeps every intermediate of the whole batch
(siMLPe's 256 windows: 3.4 MB a tensor, so each operation streams from memory) and adds the residual's
gradient to the product's in a pass of its own. :func:`block_stack` runs a piece of windows through all
the blocks while its temporaries stay in cache, keeping what the backward needs (each block's input, the
norm's input and statistics: what autograd keeps too); the backward runs each piece back through the
blocks, with the residual's gradient as the ``C`` of ``C += Wᵀ gy`` and the weight gradients accumulated
over the pieces in place. The operations are the blocks' own (the product, ``native_layer_norm`` and its
backward), so the outputs equal theirs and the gradients autograd's to float rounding (a weight's gradient
is a sum over pieces instead of one product; tests/models/test_simlpe.py), but for the FC's bias: it adds
``b[s]`` to every channel of coefficient row s and the norm subtracts each row's mean over its channels, so
it cancels exactly (``SiMLPe.inert_parameters``). The stack leaves it out, sparing a copy of it into every
product and a sum for its gradient, which is zero. Each block's output takes the memory of its norm's
output, which nothing keeps. On the development CPU a training step of ``h36m3d/simlpe`` takes about 15%
less CPU than autograd's; pieces of 64 windows against one piece of 256: 12% less in the forward, 3% in the
backward; the bias left out and the outputs in place: another 10% (benchmarks/RESULTS.md).
"""

from __future__ import annotations

import torch
from torch import nn
from torch.autograd.function import once_differentiable

__all__ = ["block_stack", "TRAINING_PIECE"]

TRAINING_PIECE = 64  # windows a piece on a CPU: a (S, 64, C) float32 tensor of H3.6M is 845 KB


def block_stack(h: torch.Tensor, blocks: nn.ModuleList) -> torch.Tensor:
    """``h`` (S, B, C) through every block (``fc``: Linear(S, S) on the S axis, ``norm``: LayerNorm(C));
    differentiable in ``h`` and the blocks' parameters."""
    if not len(blocks):
        return h
    piece = TRAINING_PIECE if h.device.type == "cpu" else h.shape[1]  # an accelerator: the whole batch
    params = [t for block in blocks for t in (block.fc.weight, block.fc.bias, block.norm.weight, block.norm.bias)]
    return _BlockStack.apply(h, piece, blocks[0].norm.eps, *params)


class _BlockStack(torch.autograd.Function):
    @staticmethod
    def forward(ctx, h: torch.Tensor, piece: int, eps: float, *params: torch.Tensor) -> torch.Tensor:
        s, _, c = h.shape
        out, saved = torch.empty_like(h, memory_format=torch.contiguous_format), []
        for x, last in zip(h.split(piece, dim=1), out.split(piece, dim=1)):
            x = x.contiguous()  # (S, p, C)
            for w, _, gamma, beta in zip(*[iter(params)] * 4):
                y = torch.mm(w, x.view(s, -1)).view_as(x)  # (S, p, C); the bias cancels in the norm
                n, mean, rstd = torch.native_layer_norm(y, (c,), gamma, beta, eps)
                saved += [x, y, mean, rstd]
                x = n.add_(x)  # the norm's output is not kept: the block's output takes its memory
            last.copy_(x)
        ctx.piece, ctx.num_params = piece, len(params)
        ctx.save_for_backward(*params, *saved)
        return out

    @staticmethod
    @once_differentiable
    def backward(ctx, grad: torch.Tensor):
        params, saved = ctx.saved_tensors[: ctx.num_params], ctx.saved_tensors[ctx.num_params :]
        grads = [torch.zeros_like(p) for p in params]
        s, batch, c = grad.shape
        blocks = ctx.num_params // 4
        outs = []
        for k, start in enumerate(range(0, batch, ctx.piece)):
            g = grad.narrow(1, start, min(ctx.piece, batch - start)).clone(memory_format=torch.contiguous_format)
            piece = saved[4 * blocks * k : 4 * blocks * (k + 1)]
            for i in reversed(range(blocks)):  # g: the gradient of block i's output, (S, p, C)
                x, y, mean, rstd = piece[4 * i : 4 * i + 4]
                w, _, gamma, beta = params[4 * i : 4 * i + 4]
                gy, ggamma, gbeta = torch.ops.aten.native_layer_norm_backward(
                    g, y, (c,), mean, rstd, gamma, beta, [True, True, True]
                )
                grads[4 * i].addmm_(gy.view(s, -1), x.view(s, -1).T)  # dW = gy xᵀ; the bias's stays 0
                grads[4 * i + 2].add_(ggamma)
                grads[4 * i + 3].add_(gbeta)
                g.view(s, -1).addmm_(w.T, gy.view(s, -1))  # the residual's gradient + Wᵀ gy: block i's input
            outs.append(g)
        return (torch.cat(outs, dim=1), None, None, *grads)
