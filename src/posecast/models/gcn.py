"""The graph network LTD and HisRepItself share (Mao et al. 2019, 2020; SPEC §11).

Nodes are the ``node_n`` coordinates of the modelled joints (H3.6M: 22 joints × xyz = 66), each with a
feature vector (DCT coefficients of its trajectory). Shapes are ``(B, node_n, F)``.

- ``GraphConvolution``: ``att @ (x @ W) + b`` with a learned dense adjacency ``att`` (node_n × node_n),
  ``W`` (in × out), ``b`` (out); all three start uniform(±1/√out).
- ``GC_Block``: twice [gc → BatchNorm1d over the node_n·F values of a sample → tanh → dropout], plus its input.
- ``GCN``: gc1 → BN → tanh → dropout, ``num_stage`` blocks, ``gc7`` back to the input size, plus the input.

Module and parameter names are the authors' (``gc1.att``, ``gcbs.N.bn2.running_mean``, ``gc7.weight``, …)
so their ``state_dict`` loads 1:1.

**The SPL variant** (``JointSPL`` in place of ``gc7``). The network already works per node, but its last
layer still predicts every node from all nodes at once through ``att``. The SPL instead predicts the
joints in kinematic-chain order: joint k's output (its 3 coordinates × F_out coefficients) comes from a
small MLP of its own 3 nodes' hidden features *and its parent's predicted output* (sparse SPL; the parent
is the nearest predicted ancestor, ``Skeleton.modelled_parents("xyz")``). What changes: the last layer's
node mixing is no longer a free dense matrix but follows the tree, and a joint's trajectory is decoded
conditioned on where its parent's trajectory goes, the SPL's idea (a hand moves relative to its elbow).
The blocks before it still mix all nodes, so each joint's context is global.
"""

from __future__ import annotations

import math

import torch
from torch import nn

from posecast.models.heads.spl import SPLConfig, SPLHead, spl_inputs
from posecast.skeleton import Skeleton

__all__ = ["GraphConvolution", "GC_Block", "GCN", "JointSPL"]


class GraphConvolution(nn.Module):
    """``(B, node_n, in) → (B, node_n, out)``: ``att @ (x @ W) + b``."""

    def __init__(self, in_features: int, out_features: int, *, node_n: int):
        super().__init__()
        self.in_features, self.out_features = in_features, out_features
        self.weight = nn.Parameter(torch.empty(in_features, out_features))
        self.att = nn.Parameter(torch.empty(node_n, node_n))
        self.bias = nn.Parameter(torch.empty(out_features))
        self.reset_parameters()

    def reset_parameters(self) -> None:
        bound = 1.0 / math.sqrt(self.out_features)  # the authors' stdv: from W's output size
        for p in (self.weight, self.att, self.bias):
            nn.init.uniform_(p, -bound, bound)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return torch.matmul(self.att, torch.matmul(x, self.weight)) + self.bias


def _norm_act(bn: nn.BatchNorm1d, y: torch.Tensor, drop: nn.Dropout) -> torch.Tensor:
    """BatchNorm over the node_n·F values of each sample, tanh, dropout."""
    return drop(torch.tanh(bn(y.flatten(1)).view_as(y)))


class GC_Block(nn.Module):  # noqa: N801  (the authors' class name: their state_dict's layout)
    """A residual block: ``x + [gc → BN → tanh → dropout]²`` at constant width."""

    def __init__(self, features: int, *, node_n: int, dropout: float):
        super().__init__()
        self.gc1 = GraphConvolution(features, features, node_n=node_n)
        self.bn1 = nn.BatchNorm1d(node_n * features)
        self.gc2 = GraphConvolution(features, features, node_n=node_n)
        self.bn2 = nn.BatchNorm1d(node_n * features)
        self.do = nn.Dropout(dropout)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        y = _norm_act(self.bn1, self.gc1(x), self.do)
        y = _norm_act(self.bn2, self.gc2(y), self.do)
        return y + x


class GCN(nn.Module):
    """``(B, node_n, F) → (B, node_n, F)``: gc1, ``num_stage`` blocks, the output layer, plus the input.

    ``out_layer``: what maps the hidden features back to F (default the authors' ``gc7``, a graph
    convolution; ``JointSPL`` for the SPL variant, stored as ``spl``).
    """

    def __init__(
        self,
        input_feature: int,
        hidden_feature: int,
        *,
        node_n: int,
        num_stage: int,
        dropout: float,
        out_layer: nn.Module | None = None,
    ):
        super().__init__()
        self.gc1 = GraphConvolution(input_feature, hidden_feature, node_n=node_n)
        self.bn1 = nn.BatchNorm1d(node_n * hidden_feature)
        self.gcbs = nn.ModuleList(GC_Block(hidden_feature, node_n=node_n, dropout=dropout) for _ in range(num_stage))
        if out_layer is None:
            self.gc7 = GraphConvolution(hidden_feature, input_feature, node_n=node_n)
        else:
            self.spl = out_layer
        self.do = nn.Dropout(dropout)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        y = _norm_act(self.bn1, self.gc1(x), self.do)
        for block in self.gcbs:
            y = block(y)
        last = self.gc7 if hasattr(self, "gc7") else self.spl
        return last(y) + x


class JointSPL(nn.Module):
    """The SPL in place of ``gc7``: ``(B, 3K, H) → (B, 3K, F)``, joint by joint along the kinematic tree.

    Joint k's context is its 3 nodes' hidden features (3·H values); it predicts its 3 × F outputs from
    them and its parent's predicted 3 × F (``SPLHead`` with ``per_joint``; see the module docstring).
    """

    def __init__(self, hidden_feature: int, out_feature: int, *, skeleton: Skeleton, options: SPLConfig):
        super().__init__()
        inputs = spl_inputs(
            skeleton.modelled_parents("xyz"), variant=options.variant, tree=options.tree, seed=options.tree_seed
        )
        self.out_feature = out_feature
        self.head = SPLHead(
            3 * hidden_feature, inputs=inputs, joint_size=3 * out_feature, hidden=options.hidden, per_joint=True
        )

    def forward(self, y: torch.Tensor) -> torch.Tensor:
        batch, nodes, hidden = y.shape
        out = self.head(y.reshape(batch, nodes // 3, 3 * hidden))  # (B, K·3·F): joint k's x, y, z rows
        return out.view(batch, nodes, self.out_feature)
