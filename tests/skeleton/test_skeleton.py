import json
import math
from pathlib import Path

import numpy as np
import pytest
import roma
import torch
from torch.testing import assert_close

from posecast.errors import InputError
from posecast.rotations import expmap_to_rotmat
from posecast.skeleton import SKELETON_NAMES, Skeleton, get_skeleton

#: an independent copy of the published skeleton constants, kept beside the repository (not in it): where it is
#: present, the presets are checked against it
REFERENCE_SKELETONS = Path(__file__).resolve().parents[2].parent / "shared" / "spec" / "skeletons.json"


def _naive_fk(skel: Skeleton, local: torch.Tensor):
    """Joint by joint, straight from the composition rule of skeletons.json."""
    off = skel.offsets_tensor(local)
    glob, pos = [None] * skel.num_joints, [None] * skel.num_joints
    for j, p in enumerate(skel.parents):
        if p < 0:
            glob[j], pos[j] = local[..., j, :, :], torch.zeros_like(local[..., j, :, 0])
        elif skel.composition == "right":
            glob[j] = glob[p] @ local[..., j, :, :]
            pos[j] = pos[p] + (glob[p] @ off[j, :, None])[..., 0]
        else:
            glob[j] = local[..., j, :, :] @ glob[p]
            pos[j] = pos[p] + (off[j][None, :] @ glob[p])[..., 0, :]
    return torch.stack(glob, -3), torch.stack(pos, -2)


@pytest.mark.parametrize("name", SKELETON_NAMES)
def test_fk_matches_joint_by_joint_reference(name):
    skel = get_skeleton(name)
    torch.manual_seed(0)
    local = roma.random_rotmat((2, 3, skel.num_joints)).double()
    glob, pos = _naive_fk(skel, local)
    assert_close(skel.local_to_global(local), glob)
    assert_close(skel.forward_kinematics(local), pos)


@pytest.mark.parametrize("name", SKELETON_NAMES)
def test_positions_mm_match_the_hand_written_fk_of_skeletons_json(name, fk_by_hand):
    """The preset built from skeletons.json (units, offsets, composition) against the JSON read by hand."""
    skel = get_skeleton(name)
    rng = np.random.default_rng(4)
    expmap = rng.normal(scale=0.6, size=(3, skel.num_joints, 3))
    positions = skel.positions_mm(expmap_to_rotmat(torch.as_tensor(expmap)))
    assert_close(positions, torch.as_tensor(fk_by_hand(expmap, name)), rtol=1e-9, atol=1e-6)


def test_smpl_offsets_are_in_thigh_units():
    smpl = get_skeleton("smpl")
    assert np.linalg.norm(smpl.offsets[4]) == pytest.approx(1.0)  # l_knee − l_hip: one thigh
    assert smpl.offsets[0] == (0.0, 0.0, 0.0)
    if REFERENCE_SKELETONS.exists():
        rest = np.asarray(json.loads(REFERENCE_SKELETONS.read_text())["smpl"]["rest_joint_locations_m"])
        assert np.linalg.norm(rest[4] - rest[1]) == pytest.approx(0.365560, abs=1e-6)


def test_h36m_offsets_divided_by_442_894413():
    h36m = get_skeleton("h36m")
    assert h36m.offsets[7] == pytest.approx((0.0, -1.0, 0.0))
    assert h36m.offsets[2][1] == pytest.approx(-442.894612 / 442.894413)
    assert h36m.num_joints == 32 and h36m.num_major == 21 and h36m.composition == "left"


def test_hand_solved_pose_smpl_right_multiplication():
    # Bend the left hip 90° about x: the knee offset (mostly −y) swings towards ±z.
    smpl = get_skeleton("smpl")
    local = torch.eye(3, dtype=torch.float64).repeat(24, 1, 1)
    local[1] = expmap_to_rotmat(torch.tensor([math.pi / 2, 0, 0], dtype=torch.float64))
    pos = smpl.forward_kinematics(local)
    off = torch.tensor(smpl.offsets, dtype=torch.float64)
    ox, oy, oz = off[4]
    # Rx(90°) @ (x, y, z) = (x, −z, y)
    assert_close(pos[4], off[1] + torch.stack([ox, -oz, oy]))
    assert_close(pos[2], off[2])  # the other hip does not move


def test_hand_solved_pose_h36m_left_multiplication():
    h36m = get_skeleton("h36m")
    local = torch.eye(3, dtype=torch.float64).repeat(32, 1, 1)
    rz = expmap_to_rotmat(torch.tensor([0, 0, math.pi / 2], dtype=torch.float64))
    local[1] = rz
    pos = h36m.forward_kinematics(local)
    off = torch.tensor(h36m.offsets, dtype=torch.float64)
    # row vector times Rz(90°) (column form [[0,-1,0],[1,0,0],[0,0,1]]): (x, y, z) @ Rz = (y, −x, z)
    x, y, z = off[2]
    assert_close(pos[2], off[1] + torch.stack([y, -x, z]))


def test_full_from_major_and_major_parents():
    smpl = get_skeleton("smpl")
    major = roma.random_rotmat((4, 15))
    full = smpl.full_from_major(major)
    assert_close(full[:, list(smpl.major_joints)], major)
    assert_close(full[:, 0], torch.eye(3).expand(4, 3, 3))
    # SMPL-15: joints 1, 2, 3 hang from the (non-major) root; 4 (l_knee) from 1 (l_hip) = index 0
    assert smpl.major_parents[:4] == (-1, -1, -1, 0)
    with pytest.raises(ValueError, match="has 15 major joints, got 14"):
        smpl.full_from_major(roma.random_rotmat((4, 14)))


def test_unknown_skeleton():
    with pytest.raises(InputError, match="unknown skeleton"):
        get_skeleton("cmu-31")


def test_cmu_preset_and_positions_in_mm():
    import json
    from importlib import resources

    import numpy as np
    import torch

    from posecast.skeleton import get_skeleton

    cmu = get_skeleton("cmu")
    presets = json.loads((resources.files("posecast.skeleton") / "skeletons.json").read_text())
    spec = presets["cmu"]
    assert cmu.num_joints == 38 and len(cmu.position_joints) == 25 and 0 not in cmu.major_joints
    assert cmu.coinciding == ((16, 15), (20, 15), (24, 23), (27, 23), (29, 15), (33, 32), (36, 32))
    # at rest a joint sits at the sum of the offsets down its chain, in LTD units
    offsets, rest = np.asarray(spec["bone_offsets_ltd"]), np.zeros((38, 3))
    for j, p in enumerate(cmu.parents):
        rest[j] = rest[p] + offsets[j] if p >= 0 else 0
    positions = cmu.positions_mm(torch.eye(3, dtype=torch.float64).expand(38, 3, 3))
    np.testing.assert_allclose(positions.numpy(), rest, atol=1e-9)
    # the root's own rotation is never applied (docs/protocols/mpjpe.md#positions): turning it moves nothing
    turned = torch.eye(3, dtype=torch.float64).repeat(38, 1, 1)
    turned[0] = torch.tensor([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]], dtype=torch.float64)
    np.testing.assert_allclose(cmu.positions_mm(turned).numpy(), rest, atol=1e-9)
    h36m = get_skeleton("h36m")
    assert len(h36m.position_joints) == 22
    assert h36m.mm_per_unit == pytest.approx(442.894413) == np.linalg.norm(presets["h36m"]["bone_offsets_mm"][7])


@pytest.mark.parametrize("name", SKELETON_NAMES)
def test_skeleton_dict_round_trip_keeps_the_position_fields(name):
    from posecast.skeleton import skeleton_from_dict

    skel = get_skeleton(name)
    assert skeleton_from_dict(skel.to_dict()) == skel


@pytest.mark.parametrize("name", SKELETON_NAMES)
@pytest.mark.parametrize("dtype", [torch.float32, torch.float64])
def test_fast_forward_kinematics_equals_the_level_by_level_products_bit_for_bit(name, dtype):
    """forward_kinematics / positions_mm / expmap_positions_mm (component-major, in pieces of frames) give
    the values of local_to_global + positions_from_global (batched 3×3 products) to the last bit, with the
    root turned or not, for any leading shape; exp-maps with zero and tiny angles included."""
    skel = get_skeleton(name)
    gen = torch.Generator().manual_seed(5)
    expmap = (torch.rand(3, 1500, skel.num_joints, 3, generator=gen, dtype=torch.float64) - 0.5) * 4
    expmap[:, ::7, ::2] = 0.0
    expmap[:, ::5, 1::3] *= 1e-7
    expmap = expmap.to(dtype)
    local = expmap_to_rotmat(expmap)  # (3, 1500, J, 3, 3): more frames than one piece
    assert torch.equal(skel.forward_kinematics(local), skel.positions_from_global(skel.local_to_global(local)))
    unturned = local.clone()
    unturned[..., list(skel.levels[0]), :, :] = torch.eye(3, dtype=dtype)
    expected = skel.positions_from_global(skel.local_to_global(unturned)) * skel.mm_per_unit
    assert torch.equal(skel.positions_mm(local), expected)
    assert torch.equal(skel.expmap_positions_mm(expmap), expected)
    assert skel.positions_mm(local[0, 0]).shape == (skel.num_joints, 3)  # no leading axes
    assert skel.expmap_positions_mm(expmap[:, :0]).shape == (3, 0, skel.num_joints, 3)


def test_forward_kinematics_keeps_gradients():
    """Positions are differentiable: the same gradients as through the batched 3×3 products."""
    skel = get_skeleton("h36m")
    expmap = (0.3 * torch.randn(2, 4, 32, 3, dtype=torch.float64)).requires_grad_()
    (grad,) = torch.autograd.grad(skel.forward_kinematics(expmap_to_rotmat(expmap)).square().sum(), expmap)
    fk = skel.positions_from_global(skel.local_to_global(expmap_to_rotmat(expmap)))
    (expected,) = torch.autograd.grad(fk.square().sum(), expmap)
    assert_close(grad, expected)
    assert grad.abs().sum() > 0
