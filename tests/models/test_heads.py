"""The output heads: the SPL's dependency structure, its batched-by-depth computation, parameter counts."""

from __future__ import annotations

import pytest
import torch
from torch import nn

from posecast.models.heads import DenseHead, LinearHead, SPLHead, SPLTree, SPLVariant, spl_inputs
from posecast.skeleton import SKELETON_NAMES, get_skeleton

# Every variant along every tree (``indep`` reads no tree: once).
VARIANTS = [(v.value, t.value) for v in SPLVariant for t in SPLTree if v != SPLVariant.indep or t == SPLTree.kinematic]


def make_spl(skeleton: str = "smpl", *, variant: str = "dense", tree: str = "kinematic", size: int = 3, seed: int = 0):
    parents = get_skeleton(skeleton).major_parents
    inputs = spl_inputs(parents, variant=variant, tree=tree, seed=seed)
    return SPLHead(7, inputs=inputs, joint_size=size, hidden=5).double()


def naive_spl(head: SPLHead, context: torch.Tensor, *, given: torch.Tensor | None = None) -> torch.Tensor:
    """Reference: each joint's own MLP called once, in an order where its inputs are already computed."""
    out: dict[int, torch.Tensor] = {}
    pending = list(range(head.num_joints))
    while pending:
        for k in [k for k in pending if all(i in out for i in head.inputs[k])]:
            w1, b1, w2, b2 = head.joint_layers(k)
            source = (
                out if given is None else {j: given[..., j * head.joint_size : (j + 1) * head.joint_size] for j in out}
            )
            x = torch.cat([context, *(source[i] for i in head.inputs[k])], dim=-1)
            out[k] = nn.functional.linear(torch.relu(nn.functional.linear(x, w1, b1)), w2, b2)
            pending.remove(k)
    return torch.cat([out[k] for k in range(head.num_joints)], dim=-1)


# --- which joints a joint reads -----------------------------------------------------------------


def test_spl_inputs_follow_the_smpl_chain():
    parents = get_skeleton("smpl").major_parents
    sparse = spl_inputs(parents, variant="sparse")
    dense = spl_inputs(parents, variant="dense")
    assert sparse == tuple((p,) if p >= 0 else () for p in parents)
    assert dense[13] == (11, 8, 6, 5, 2)  # nearest first, up to the spine root
    # the arithmetic behind the authors' count (docs/models/spl.md#parameter-counts)
    assert sum(len(row) for row in dense) == 36
    assert spl_inputs(parents, variant="indep") == ((),) * 15


def test_spl_inputs_reverse_reads_children_and_descendants():
    parents = get_skeleton("smpl").major_parents
    children = spl_inputs(parents, variant="sparse", tree="reverse")
    descendants = spl_inputs(parents, variant="dense", tree="reverse")
    assert children[6] == (7, 8, 9)
    assert descendants[6] == (7, 8, 9, 10, 11, 12, 13, 14)
    assert children[13] == () and descendants[13] == ()
    dense = spl_inputs(parents, variant="dense")
    assert all((k in descendants[j]) == (j in dense[k]) for j in range(15) for k in range(15))


def test_spl_inputs_random_tree_is_a_seeded_relabelling():
    parents = get_skeleton("smpl").major_parents
    first = spl_inputs(parents, variant="dense", tree="random", seed=3)
    assert first == spl_inputs(parents, variant="dense", tree="random", seed=3)
    assert first != spl_inputs(parents, variant="dense", tree="random", seed=4)
    assert first != spl_inputs(parents, variant="dense")
    kinematic = spl_inputs(parents, variant="dense")
    assert sorted(map(len, first)) == sorted(map(len, kinematic))  # same shape, same parameter count
    sparse = spl_inputs(parents, variant="sparse", tree="random", seed=3)
    assert all(row[:1] == sparse[k] for k, row in enumerate(first))  # a random tree: dense = its ancestors


# --- the batched layer is the per-joint MLPs --------------------------------------------------


@pytest.mark.parametrize("skeleton", SKELETON_NAMES)
@pytest.mark.parametrize(("variant", "tree"), VARIANTS)
def test_spl_equals_per_joint_reference(skeleton, variant, tree):
    torch.manual_seed(0)
    head = make_spl(skeleton, variant=variant, tree=tree)
    context = torch.randn(2, 3, 7, dtype=torch.float64)
    torch.testing.assert_close(head(context), naive_spl(head, context))


@pytest.mark.parametrize(("variant", "tree"), VARIANTS)
def test_spl_joint_depends_directly_on_exactly_its_inputs(variant, tree):
    """Jacobian of each joint's output w.r.t. the predictions it reads, with the context fixed."""
    torch.manual_seed(0)
    head = make_spl(variant=variant, tree=tree)
    context = torch.randn(7, dtype=torch.float64)
    given = torch.randn(15 * 3, dtype=torch.float64)
    jacobian = torch.autograd.functional.jacobian(lambda g: head(context, joint_inputs=g), given)  # (K·M, K·M)
    blocks = jacobian.view(15, 3, 15, 3).abs().sum((1, 3)) > 0  # (K out, K in)
    expected = torch.zeros(15, 15, dtype=torch.bool)
    for k, row in enumerate(head.inputs):
        expected[k, list(row)] = True
    assert torch.equal(blocks, expected), f"{variant}/{tree}: got\n{blocks.int()}\nexpected\n{expected.int()}"


def test_spl_reading_its_own_predictions_is_its_forward():
    torch.manual_seed(0)
    head = make_spl(variant="sparse")
    context = torch.randn(4, 7, dtype=torch.float64)
    own = head(context)
    torch.testing.assert_close(head(context, joint_inputs=own), own)
    torch.testing.assert_close(head(context, joint_inputs=own), naive_spl(head, context, given=own))


@pytest.mark.parametrize(("variant", "reaches"), [("sparse", True), ("indep", False)])
def test_spl_sparse_output_depends_on_its_ancestors_through_the_chain(variant, reaches):
    torch.manual_seed(0)
    head = make_spl(variant=variant)
    out = head(torch.randn(7, dtype=torch.float64)).view(15, 3)
    grad = torch.autograd.grad(out[13].sum(), head.output_bias)[0]  # rows in processing order
    spine_root = head._position[2]  # joint 13's chain: 11, 8, 6, 5, 2
    assert bool(grad[spine_root].abs().sum() > 0) == reaches


def test_spl_is_computed_one_group_per_depth():
    # protocol of the performance rule: the kinematic variants take one batched step per tree depth
    assert make_spl(variant="dense").num_levels == 6
    assert make_spl(variant="sparse").num_levels == 6
    assert make_spl(variant="indep").num_levels == 1


@pytest.mark.parametrize(("variant", "tree"), VARIANTS)
def test_spl_parameter_count_is_that_of_the_per_joint_mlps(variant, tree):
    head = make_spl(variant=variant, tree=tree)
    expected = sum((7 + 3 * len(row)) * 5 + 5 + 5 * 3 + 3 for row in head.inputs)
    assert sum(p.numel() for p in head.parameters()) == expected


def test_spl_initialisation_matches_nn_linear_bounds():
    torch.manual_seed(0)
    head = SPLHead(100, inputs=spl_inputs(get_skeleton("smpl").major_parents, variant="dense"), joint_size=9, hidden=64)
    for k in (0, 13):
        w1, _, w2, _ = head.joint_layers(k)
        assert w1.abs().max() <= 1 / w1.shape[1] ** 0.5
        assert w2.abs().max() <= 1 / 64**0.5


def test_spl_follows_the_input_dtype_and_leading_shape():
    head = make_spl().float()
    out = head(torch.randn(2, 3, 4, 7))
    assert out.shape == (2, 3, 4, 45) and out.dtype == torch.float32


def test_dense_and_linear_heads():
    dense, linear = DenseHead(1024, 135, hidden=960), LinearHead(1024, 45)
    assert sum(p.numel() for p in dense.parameters()) == 1024 * 960 + 960 + 960 * 135 + 135
    assert sum(p.numel() for p in linear.parameters()) == 46_125
    assert dense(torch.randn(2, 3, 1024)).shape == (2, 3, 135)
