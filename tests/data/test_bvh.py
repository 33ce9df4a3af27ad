"""BVH: write → read round trips on the presets, hand-solved tiny files, and errors that name file and line."""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch

from posecast.data.formats.bvh import BVH_ROTATION_ORDERS, BvhMotion, read_bvh, write_bvh
from posecast.errors import InputError
from posecast.rotations import expmap_to_rotmat
from posecast.skeleton import SKELETON_NAMES, get_skeleton


def random_expmap(rng: np.random.Generator, frames: int, joints: int) -> np.ndarray:
    """(frames, joints, 3) axis-angles with angles up to π (gimbal-lock neighbourhoods included)."""
    axis = rng.normal(size=(frames, joints, 3))
    axis /= np.linalg.norm(axis, axis=-1, keepdims=True)
    return axis * rng.uniform(0, math.pi, size=(frames, joints, 1))


def fk(expmap: np.ndarray, skeleton) -> torch.Tensor:
    return skeleton.forward_kinematics(expmap_to_rotmat(torch.as_tensor(expmap, dtype=torch.float64)))


@pytest.mark.parametrize("name", SKELETON_NAMES)
@pytest.mark.parametrize("order", ["ZYX", "ZXY", "XYZ"])
def test_round_trip_positions_and_rotations(tmp_path, name, order):
    skel = get_skeleton(name)
    rng = np.random.default_rng(7)
    expmap = random_expmap(rng, 6, skel.num_joints)
    trans = rng.normal(size=(6, 3))
    path = write_bvh(tmp_path / f"{name}.bvh", expmap, skeleton=skel, fps=60, trans=trans, rotation_order=order)
    motion = read_bvh(path)
    assert isinstance(motion, BvhMotion)
    assert motion.skeleton == name and motion.expmap.shape == expmap.shape
    assert motion.fps == pytest.approx(60, rel=1e-6)
    torch.testing.assert_close(fk(motion.expmap, skel), fk(expmap, skel), atol=1e-5, rtol=0)
    torch.testing.assert_close(
        expmap_to_rotmat(torch.as_tensor(motion.expmap, dtype=torch.float64)),
        expmap_to_rotmat(torch.as_tensor(expmap)),
        atol=1e-5,
        rtol=0,
    )
    np.testing.assert_allclose(motion.trans, trans, atol=1e-5)


@pytest.mark.parametrize("name", SKELETON_NAMES)
def test_file_hierarchy_alone_gives_the_same_positions(tmp_path, name):
    """Read as a plain BVH (right composition, file joint order, scaled offsets): same positions."""
    skel = get_skeleton(name)
    expmap = random_expmap(np.random.default_rng(3), 4, skel.num_joints)
    path = write_bvh(tmp_path / "x.bvh", expmap, skeleton=skel, fps=25, scale=40.0)
    plain = read_bvh(path, match_preset=False)
    assert plain.skeleton == "bvh" and plain.meta["composition"] == "right"
    own = plain.to_skeleton(unit=40.0)
    positions = fk(plain.expmap, own)
    order = [plain.joint_names.index(n) for n in skel.joint_names]
    torch.testing.assert_close(positions[:, order], fk(expmap, skel), atol=1e-5, rtol=0)
    leaves = {j for j in range(skel.num_joints) if j not in skel.parents}
    assert {plain.joint_names[j] for j in plain.end_sites} == {skel.joint_names[j] for j in leaves}


def test_every_rotation_order_is_allowed(tmp_path):
    skel = get_skeleton("smpl")
    expmap = random_expmap(np.random.default_rng(0), 2, skel.num_joints)
    for order in BVH_ROTATION_ORDERS:
        motion = read_bvh(write_bvh(tmp_path / f"{order}.bvh", expmap, skeleton=skel, fps=30, rotation_order=order))
        torch.testing.assert_close(fk(motion.expmap, skel), fk(expmap, skel), atol=1e-5, rtol=0)
    with pytest.raises(InputError, match="rotation order"):
        write_bvh(tmp_path / "bad.bvh", expmap, skeleton=skel, fps=30, rotation_order="XXY")


# A three-joint chain root → a → b with an End Site, in two channel orders, positions solved by hand.
TINY = """HIERARCHY
ROOT root
{{
  OFFSET 0 0 0
  CHANNELS 6 Xposition Yposition Zposition {root}
  JOINT a
  {{
    OFFSET 0 1 0
    CHANNELS 3 {joint}
    JOINT b
    {{
      OFFSET 0 1 0
      CHANNELS 3 {joint}
      End Site
      {{
        OFFSET 0 0.5 0
      }}
    }}
  }}
}}
MOTION
Frames: 1
Frame Time: 0.0333333
{frame}
"""


def positions(motion: BvhMotion) -> np.ndarray:
    skel = motion.to_skeleton()
    return fk(motion.expmap, skel).numpy()[0] + motion.trans[0]


def test_tiny_zxy(tmp_path):
    # Root at (1, 2, 3), root R = Rz(90); a: R = Rz(90) Rx(90) ("Zrotation Xrotation Yrotation" = 90 90 0).
    # a = (1,2,3) + Rz90 (0,1,0) = (0, 2, 3); b = a + Rz90 Rz90 Rx90 (0,1,0) = a + Rz180 (0,0,1) = (0, 2, 4).
    text = TINY.format(
        root="Zrotation Xrotation Yrotation", joint="Zrotation Xrotation Yrotation", frame="1 2 3 90 0 0 90 90 0 0 0 0"
    )
    path = tmp_path / "zxy.bvh"
    path.write_text(text)
    motion = read_bvh(path)
    assert motion.joint_names == ("root", "a", "b") and motion.parents == (-1, 0, 1)
    assert motion.fps == pytest.approx(30.0, rel=1e-5)
    np.testing.assert_allclose(motion.end_sites[2], [0, 0.5, 0])
    np.testing.assert_allclose(positions(motion), [[1, 2, 3], [0, 2, 3], [0, 2, 4]], atol=1e-6)  # float32 storage


def test_tiny_xyz(tmp_path):
    # Root R = Rz(90) (X Y Z = 0 0 90); a: R = Rx(90) Ry(0) Rz(90).
    # a = Rz90 (0,1,0) = (-1, 0, 0); b = a + Rz90 Rx90 Rz90 (0,1,0) = a + Rz90 Rx90 (-1,0,0) = a + (0,-1,0).
    text = TINY.format(
        root="Xrotation Yrotation Zrotation", joint="Xrotation Yrotation Zrotation", frame="0 0 0 0 0 90 90 0 90 0 0 0"
    )
    path = tmp_path / "xyz.bvh"
    path.write_text(text)
    np.testing.assert_allclose(positions(read_bvh(path)), [[0, 0, 0], [-1, 0, 0], [-1, -1, 0]], atol=1e-6)


def _tiny(frame: str = "0 0 0 0 0 0 0 0 0 0 0 0") -> str:
    return TINY.format(root="Zrotation Xrotation Yrotation", joint="Zrotation Xrotation Yrotation", frame=frame)


@pytest.mark.parametrize(
    ("text", "line", "message"),
    [
        (_tiny().replace("HIERARCHY", "HIERARCHIE"), 1, "expected HIERARCHY"),
        (_tiny().replace("OFFSET 0 1 0", "OFFSET 0 one 0", 1), 8, "not numbers"),
        (_tiny().replace("CHANNELS 3", "CHANNELS 4", 1), 9, "declares 4 channels"),
        (_tiny(frame="0 0 0 0 0 0 0 0 0 0 0"), 24, "has 11 values, the hierarchy has 12 channels"),
        (_tiny(frame="0 0 0 0 0 nan 0 0 0 0 0 0"), 24, "NaN"),
        (_tiny().replace("Frames: 1", "Frames: 2"), 24, "'Frames: 2' but 1 frame lines follow"),
        (_tiny().replace("  JOINT a", "  JOINT"), 6, "expected 'JOINT name'"),
    ],
    ids=["header", "offset", "channel-count", "frame-width", "nan", "frame-count", "joint-name"],
)
def test_errors_name_file_and_line(tmp_path, text, line, message):
    path = tmp_path / "bad.bvh"
    path.write_text(text)
    with pytest.raises(InputError, match=message) as err:
        read_bvh(path)
    assert str(err.value).startswith(f"{path}:{line}:")
    assert "\n" not in str(err.value)


def test_missing_file_and_truncated_file(tmp_path):
    with pytest.raises(InputError, match="file not found"):
        read_bvh(tmp_path / "none.bvh")
    path = tmp_path / "cut.bvh"
    path.write_text(_tiny().split("MOTION")[0])
    with pytest.raises(InputError, match="unexpected end of file"):
        read_bvh(path)


def test_write_rejects_wrong_shapes_and_nan(tmp_path):
    skel = get_skeleton("h36m")
    with pytest.raises(InputError, match="shape"):
        write_bvh(tmp_path / "x.bvh", np.zeros((3, 5, 3)), skeleton=skel, fps=25)
    bad = np.zeros((3, skel.num_joints, 3))
    bad[1, 2, 0] = np.nan
    with pytest.raises(InputError, match="NaN"):
        write_bvh(tmp_path / "x.bvh", bad, skeleton=skel, fps=25)


def test_real_h36m_walking_round_trip(tmp_path, h36m_dir):
    from posecast.data.formats import read_h36m

    motion = read_h36m(h36m_dir / "S5" / "walking_1.npz")
    clip = motion.expmap[200:260]
    skel = get_skeleton("h36m")
    back = read_bvh(write_bvh(tmp_path / "walk.bvh", clip, skeleton=skel, fps=motion.fps, scale=44.2894413))
    torch.testing.assert_close(fk(back.expmap, skel), fk(clip, skel), atol=1e-5, rtol=0)
