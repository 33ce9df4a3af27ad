"""The graph network LTD and HisRepItself share (Mao et al. 2019, 2020; docs/models/gcn.md#the-graph-network).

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
import numbers

import torch
from torch import nn

from posecast.errors import InputError
from posecast.models.dropout import Dropout
from posecast.models.heads.dense import DenseConfig, DenseHead
from posecast.models.heads.registry import HeadSpec
from posecast.models.heads.spl import SPLConfig, SPLHead, spl_inputs
from posecast.skeleton import Skeleton

__all__ = [
    "GraphConvolution",
    "GC_Block",
    "GCN",
    "JointSPL",
    "GRAPH_HEADS",
    "graph_output_layer",
    "load_authors_checkpoint",
]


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
        support = torch.matmul(x, self.weight)  # (B, node_n, out): one GEMM over B·node_n rows
        # att @ support as a batched product: torch.matmul of a matrix with a batch folds it as
        # (supportᵀ attᵀ)ᵀ, which copies supportᵀ and leaves a transposed result (and its gradient) to copy.
        att = self.att.expand(support.shape[0], -1, -1) if support.dim() == 3 else self.att
        return torch.matmul(att, support) + self.bias


def _norm_act(bn: nn.BatchNorm1d, y: torch.Tensor, drop: Dropout) -> torch.Tensor:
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
        self.do = Dropout(dropout)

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
        self.do = Dropout(dropout)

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


def _gc7(hidden: int, out: int, *, skeleton: Skeleton, options) -> None:
    return None  # the GCN builds the authors' own last layer, gc7


def _joint_spl(hidden: int, out: int, *, skeleton: Skeleton, options: SPLConfig | None) -> JointSPL:
    return JointSPL(hidden, out, skeleton=skeleton, options=options or SPLConfig())


def _node_dense(hidden: int, out: int, *, skeleton: Skeleton, options: DenseConfig | None) -> DenseHead:
    return DenseHead(hidden, out, hidden=(options or DenseConfig()).hidden)  # one MLP shared by every node


#: the graph form of each head a graph network can end in, by head name: ``linear`` the authors' ``gc7``
#: (None: the GCN's own), ``spl`` a ``JointSPL``, ``dense`` one ``Linear-ReLU-Linear`` shared by every node
#: (no node mixing in the last layer). LTD's and HisRep's entries list these heads (``ModelEntry.heads``).
GRAPH_HEADS = {"linear": _gc7, "spl": _joint_spl, "dense": _node_dense}


def graph_output_layer(head: HeadSpec, hidden: int, out: int, *, skeleton: Skeleton) -> nn.Module | None:
    """The GCN's last layer in the graph form of ``head`` (:data:`GRAPH_HEADS`; the factory refused any other)."""
    return GRAPH_HEADS[head.name](hidden, out, skeleton=skeleton, options=head.options)


# --- the authors' checkpoints ------------------------------------------------------------------

_OPTIONAL = "num_batches_tracked"  # BatchNorm's counter, absent from checkpoints of PyTorch < 0.4.1


def load_authors_checkpoint(model: nn.Module, checkpoint: dict, *, source: str, what: str, prefix: str = "") -> dict:
    """Load an LTD / HisRepItself ``ckpt_best.pth.tar`` (``{"epoch", "lr", "err", "state_dict", "optimizer"}``)
    or its bare ``state_dict`` into ``model``; return ``{"epoch", "err"}`` where the file has them.

    Keys may carry DataParallel's ``module.``; ``prefix`` is what posecast's module adds to the authors'
    names (LTD's network is ``gcn``). Every key and every shape is checked: an unknown or missing key, or
    a shape another configuration would have, is an :class:`InputError` naming ``source``.
    """
    if not isinstance(checkpoint, dict):
        raise InputError(f"{source}: not an {what} checkpoint (a {type(checkpoint).__name__}, not a dict)")
    state = checkpoint.get("state_dict", checkpoint)
    if not isinstance(state, dict) or not state or not all(isinstance(v, torch.Tensor) for v in state.values()):
        found = ", ".join(map(str, list(checkpoint)[:5])) or "nothing"
        raise InputError(f"{source}: not an {what} checkpoint (no 'state_dict' of tensors; found {found})")
    mapped = {prefix + str(k).removeprefix("module."): v for k, v in state.items()}
    expected = model.state_dict()
    unknown = sorted(set(mapped) - set(expected))
    if unknown:
        raise InputError(
            f"{source}: not this {what} (unknown keys {unknown[:3]}{' …' if len(unknown) > 3 else ''}; "
            f"a model of {len(getattr(model, 'gcn', model).gcbs)} stages has none)"
        )
    missing = sorted(k for k in set(expected) - set(mapped) if not k.endswith(_OPTIONAL))
    if missing:
        raise InputError(
            f"{source}: incomplete {what} checkpoint ({len(missing)} tensors missing, e.g. {missing[0]!r})"
        )
    for key, tensor in expected.items():
        if key in mapped and mapped[key].shape != tensor.shape:
            raise InputError(
                f"{source}: {key} has shape {tuple(mapped[key].shape)}, this {what} needs {tuple(tensor.shape)}"
            )
    model.load_state_dict({**expected, **mapped})
    return {k: float(checkpoint[k]) for k in ("epoch", "err") if isinstance(checkpoint.get(k), numbers.Real)}
