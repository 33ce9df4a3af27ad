"""The Structured Prediction Layer (SPL): one small MLP a joint, each reading its context and the
predictions of the joints before it in a tree (Aksan et al. 2019, §3.2 and appendix §8.1).

Joint k computes ``Linear(H)-ReLU-Linear(M)`` of ``[h_t, x̂_{i1}, x̂_{i2}, ...]`` where ``i1, i2, ...``
are its inputs (``spl_inputs``): its parent (*sparse*), all its ancestors nearest first (*dense*), or
none (*indep*), along the kinematic tree, a relabelled copy of it (*random*) or the tree reversed.

Performance: the context part of every joint's first layer is one GEMM ``(R, C) @ (C, K·H)``;
joints are then processed by depth, and the joints of one depth (and one input width) share one
batched matmul over their stacked weights, so a forward pass costs a handful of kernels per depth,
not one MLP call per joint. Every parameter belongs to exactly one joint's MLP (no padding), so the
parameter count equals that of K separate ``nn.Linear`` pairs.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass
from enum import StrEnum

import numpy as np
import torch
import torch.nn.functional as F
from torch import nn

from posecast.errors import InputError
from posecast.models.heads.registry import register_head
from posecast.models.options import Options, non_negative, positive
from posecast.skeleton import REPRESENTATIONS, Skeleton

__all__ = ["SPLHead", "SPLConfig", "SPLVariant", "SPLTree", "spl_inputs"]


class SPLVariant(StrEnum):
    """Which predictions a joint reads: its parent's, all its ancestors' (nearest first), or none."""

    sparse = "sparse"
    dense = "dense"
    indep = "indep"


class SPLTree(StrEnum):
    """The tree the variant follows: the kinematic one, a relabelled copy (``tree_seed``), or reversed."""

    kinematic = "kinematic"
    random = "random"
    reverse = "reverse"


@dataclass(frozen=True)
class SPLConfig(Options):
    """The structured prediction layer's options (Table 4: dense/kinematic, 64 or 128 units a joint).

    variant, tree: see ``spl_inputs``; tree_seed draws the relabelling of ``tree: random`` (ignored
    for the others and for ``indep``); hidden: units of each joint's MLP.
    """

    variant: SPLVariant = SPLVariant.dense
    tree: SPLTree = SPLTree.kinematic
    tree_seed: int = non_negative(0)
    hidden: int = positive(64)


def spl_inputs(
    parents: Sequence[int], *, variant: str, tree: str = "kinematic", seed: int = 0
) -> tuple[tuple[int, ...], ...]:
    """For each joint, the joints whose predictions it reads, in concatenation order.

    ``parents[k]`` is joint k's parent index (−1 for a root), e.g. ``Skeleton.major_parents``.
    ``variant``: ``"sparse"`` | ``"dense"`` | ``"indep"``; ``tree``: ``"kinematic"`` | ``"random"`` |
    ``"reverse"``. *random* keeps the tree's shape and relabels its joints with a permutation drawn
    from ``seed``, so the ablation changes the structure but not the depth profile or the number of
    parameters. *reverse* swaps the roles: a joint reads its children (*sparse*) or all its
    descendants, nearest first (*dense*).
    """
    parents = tuple(int(p) for p in parents)
    num = len(parents)
    _check_forest(parents)
    if variant == "indep":
        return tuple(() for _ in range(num))
    if tree == "random":
        perm = np.random.default_rng(seed).permutation(num)
        relabelled = [-1] * num
        for k, p in enumerate(parents):
            relabelled[perm[k]] = int(perm[p]) if p >= 0 else -1
        parents = tuple(relabelled)
    elif tree not in ("kinematic", "reverse"):
        raise InputError(f"SPL tree {tree!r}; expected 'kinematic', 'random' or 'reverse'")
    if variant not in ("sparse", "dense"):
        raise InputError(f"SPL variant {variant!r}; expected 'sparse', 'dense' or 'indep'")

    if tree != "reverse":
        if variant == "sparse":
            return tuple((p,) if p >= 0 else () for p in parents)
        return tuple(tuple(_ancestors(parents, k)) for k in range(num))
    children = [[c for c in range(num) if parents[c] == k] for k in range(num)]
    if variant == "sparse":
        return tuple(tuple(c) for c in children)
    return tuple(tuple(_descendants(children, k)) for k in range(num))


def _check_forest(parents: tuple[int, ...]) -> None:
    for k in range(len(parents)):
        seen, p = {k}, parents[k]
        while p >= 0:
            if p in seen or p >= len(parents):
                raise InputError(f"SPL parents {list(parents)} do not form a forest (joint {k})")
            seen.add(p)
            p = parents[p]


def _ancestors(parents: tuple[int, ...], k: int) -> list[int]:
    chain, p = [], parents[k]
    while p >= 0:
        chain.append(p)
        p = parents[p]
    return chain  # nearest first


def _descendants(children: list[list[int]], k: int) -> list[int]:
    found, frontier = [], list(children[k])
    while frontier:  # breadth first: nearest first, ties by joint index
        found.extend(frontier)
        frontier = [c for j in frontier for c in children[j]]
    return found


@dataclass(frozen=True)
class _Group:
    """Joints ``order[start:end]``: one depth, one input width; computed by one batched matmul."""

    start: int
    end: int
    width: int
    ready: int  # joints order[:ready] (all earlier depths) are computed before this group
    weight: int  # index into ``input_weights``, −1 when width is 0


class SPLHead(nn.Module):
    """Context ``(..., C)`` → joint predictions ``(..., K·M)`` along a tree (see the module docstring).

    ``inputs[k]`` lists the joints joint k reads (``spl_inputs``); ``joint_size`` is M, ``hidden`` is H.
    ``per_joint``: the context is ``(..., K, C)``, one vector a joint (the graph networks' node features,
    ``models/gcn.py``), instead of one ``(..., C)`` all joints share.
    Internally joints are stored in processing order (by depth, then input width); ``joint_layers``
    gives one joint's MLP back in ``nn.Linear`` form.
    """

    def __init__(
        self,
        context_size: int,
        *,
        inputs: Sequence[Sequence[int]],
        joint_size: int,
        hidden: int,
        per_joint: bool = False,
    ):
        super().__init__()
        self.per_joint = per_joint
        self.inputs = tuple(tuple(int(i) for i in row) for row in inputs)
        self.context_size, self.joint_size, self.hidden = context_size, joint_size, hidden
        num = self.num_joints = len(self.inputs)
        depth = _depths(self.inputs)
        order = sorted(range(num), key=lambda k: (depth[k], len(self.inputs[k]), k))
        position = {k: i for i, k in enumerate(order)}

        groups, index_rows, weight_shapes = [], [], []
        start = 0
        for (level, width), members in itertools.groupby(order, key=lambda k: (depth[k], len(self.inputs[k]))):
            members = list(members)
            end = start + len(members)
            ready = sum(1 for d in depth if d < level)
            weight = -1
            if width:
                weight = len(weight_shapes)
                weight_shapes.append((len(members), width * joint_size, hidden))
                index_rows.append([position[i] for k in members for i in self.inputs[k]])
            groups.append(_Group(start, end, width, ready, weight))
            start = end
        self._groups = tuple(groups)
        self._position = position
        self.register_buffer("_order", torch.tensor(order), persistent=False)
        self.register_buffer("_inverse", torch.tensor([position[k] for k in range(num)]), persistent=False)
        for g, row in enumerate(index_rows):
            self.register_buffer(f"_index{g}", torch.tensor(row), persistent=False)

        # (K·H, C) context weights and (K·H,) biases, joint-major in processing order: one GEMM for all joints.
        self.context_weight = nn.Parameter(torch.empty(num * hidden, context_size))
        self.hidden_bias = nn.Parameter(torch.empty(num * hidden))
        # Per group (G, w·M, H): the weights on the input predictions, sized exactly (no padding).
        self.input_weights = nn.ParameterList([nn.Parameter(torch.empty(shape)) for shape in weight_shapes])
        self.output_weight = nn.Parameter(torch.empty(num, hidden, joint_size))
        self.output_bias = nn.Parameter(torch.empty(num, joint_size))
        self.reset_parameters()

    def reset_parameters(self) -> None:
        """nn.Linear's default initialisation, with each joint's own fan-in."""
        hidden = self.hidden
        with torch.no_grad():
            for group in self._groups:
                bound = 1.0 / math.sqrt(self.context_size + group.width * self.joint_size)
                rows = slice(group.start * hidden, group.end * hidden)
                self.context_weight[rows].uniform_(-bound, bound)
                self.hidden_bias[rows].uniform_(-bound, bound)
                if group.width:
                    self.input_weights[group.weight].uniform_(-bound, bound)
            bound = 1.0 / math.sqrt(hidden)
            self.output_weight.uniform_(-bound, bound)
            self.output_bias.uniform_(-bound, bound)

    def forward(self, context: torch.Tensor, *, joint_inputs: torch.Tensor | None = None) -> torch.Tensor:
        """``(..., C)`` (``per_joint``: ``(..., K, C)``) → ``(..., K·M)``.

        ``joint_inputs`` ``(..., K·M)``, if given, is what the joints read as their inputs'
        predictions instead of the head's own (teacher forcing inside the layer; the tests use it
        to check which predictions each joint depends on directly).
        """
        num, hidden, size = self.num_joints, self.hidden, self.joint_size
        if self.per_joint:  # joint k's own context: (R, K, C) in processing order, one batched matmul
            lead = context.shape[:-2]
            own = context.reshape(-1, num, self.context_size).index_select(1, self._order)
            weight = self.context_weight.view(num, hidden, self.context_size)
            pre = torch.einsum("rkc,khc->rkh", own, weight) + self.hidden_bias.view(num, hidden)  # (R, K, H)
        else:
            lead = context.shape[:-1]
            flat = context.reshape(-1, self.context_size)  # (R, C), R = product of the leading axes
            pre = F.linear(flat, self.context_weight, self.hidden_bias).view(-1, num, hidden)  # (R, K, H)
        given = None
        if joint_inputs is not None:
            given = joint_inputs.reshape(-1, num, size).index_select(1, self._order)  # processing order
        outs: list[torch.Tensor] = []  # per group (R, G, M), processing order
        done, done_count = None, 0
        for group in self._groups:
            x = pre[:, group.start : group.end]  # (R, G, H)
            if group.width:
                if given is None and done_count < group.ready:
                    done = torch.cat(outs, dim=1)  # (R, ready, M): every earlier depth
                    done_count = done.shape[1]
                source = given if given is not None else done
                index = getattr(self, f"_index{group.weight}")
                read = source.index_select(1, index).view(x.shape[0], -1, group.width * size)  # (R, G, w·M)
                x = x + torch.einsum("rgi,gih->rgh", read, self.input_weights[group.weight])
            w2 = self.output_weight[group.start : group.end]  # (G, H, M)
            outs.append(torch.einsum("rgh,ghm->rgm", F.relu(x), w2) + self.output_bias[group.start : group.end])
        out = torch.cat(outs, dim=1).index_select(1, self._inverse)  # (R, K, M), joint order
        return out.reshape(*lead, num * size)

    def joint_layers(self, k: int) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor, torch.Tensor]:
        """Joint k's MLP as nn.Linear tensors ``(W1 (H, C + w·M), b1 (H,), W2 (M, H), b2 (M,))``.

        W1's columns are ``[context, inputs[k][0], inputs[k][1], ...]``, M columns an input joint.
        """
        p, hidden = self._position[k], self.hidden
        group = next(g for g in self._groups if g.start <= p < g.end)
        rows = slice(p * hidden, (p + 1) * hidden)
        w1 = self.context_weight[rows]
        if group.width:
            w1 = torch.cat([w1, self.input_weights[group.weight][p - group.start].T], dim=1)
        return w1, self.hidden_bias[rows], self.output_weight[p].T, self.output_bias[p]

    @property
    def num_levels(self) -> int:
        """How many sequential steps a forward pass takes (batched matmul groups)."""
        return len(self._groups)

    def extra_repr(self) -> str:
        return (
            f"context={self.context_size}, joints={self.num_joints}, joint_size={self.joint_size}, "
            f"hidden={self.hidden}, groups={len(self._groups)}"
        )


def _depths(inputs: tuple[tuple[int, ...], ...]) -> list[int]:
    """Depth of each joint: 0 without inputs, else one more than its deepest input."""
    depth: list[int | None] = [None] * len(inputs)

    def visit(k: int, trail: frozenset[int]) -> int:
        if depth[k] is None:
            if k in trail:
                raise InputError(f"SPL inputs contain a cycle through joint {k}")
            depth[k] = 1 + max((visit(i, trail | {k}) for i in inputs[k]), default=-1)
        return depth[k]

    for k in range(len(inputs)):
        visit(k, frozenset())
    return depth  # type: ignore[return-value]


@register_head("spl", options=SPLConfig, loss="joint_wise", tiny={"hidden": 4})  # SPL: one loss term a joint
def _spl(options: SPLConfig, *, context_size: int, skeleton: Skeleton, rep: str) -> SPLHead:
    inputs = spl_inputs(
        skeleton.modelled_parents(rep), variant=options.variant, tree=options.tree, seed=options.tree_seed
    )
    return SPLHead(context_size, inputs=inputs, joint_size=REPRESENTATIONS[rep], hidden=options.hidden)
