"""Left and right sides of joints (``posecast.skeleton.sides``): one rule for presets, BVH and ASF names."""

from __future__ import annotations

import pytest

from posecast.skeleton import CENTRE, LEFT, RIGHT, SKELETON_NAMES, get_skeleton, joint_sides, mirror_joints

# how the presets, BVH exporters (Mixamo, CMU's BVH conversion, Blender, 3ds Max) and ASF files name sides
NAMED = {
    "l_hip": LEFT,
    "r_knee": RIGHT,
    "LeftUpLeg": LEFT,
    "RightArm": RIGHT,
    "mixamorig:LeftHand": LEFT,
    "mixamorig:RightHand": RIGHT,
    "LHipJoint": LEFT,
    "RThumb": RIGHT,
    "lFoot": LEFT,
    "hand.L": LEFT,
    "Foot_R": RIGHT,
    "Bip01 L Thigh": LEFT,
    "RIGHTEYE": RIGHT,
    "r.knee": RIGHT,
    "lhipjoint": LEFT,  # glued on, with its mirror "rhipjoint" below
    "rhipjoint": RIGHT,
    "Hips": CENTRE,
    "Spine1": CENTRE,
    "head_site": CENTRE,
    "lowerback": CENTRE,  # glued "l" without a mirror ("rowerback"): a word that starts with l
    "LowerBack": CENTRE,
    "radius": CENTRE,
    "L5": CENTRE,  # a vertebra, not a side
    "mixamorig:Spine": CENTRE,
}


def test_sides_of_the_naming_schemes():
    assert dict(zip(NAMED, joint_sides(list(NAMED)))) == NAMED


def test_a_glued_prefix_needs_its_mirror():
    assert joint_sides(["lfemur"]) == (CENTRE,)
    assert joint_sides(["lfemur", "rfemur"]) == (LEFT, RIGHT)


def test_mirror_joints_swap_the_side_word_and_keep_the_rest():
    names = ["Hips", "LeftUpLeg", "mixamorig:RightArm", "RightUpLeg", "lhipjoint", "mixamorig:LeftArm", "rhipjoint"]
    assert mirror_joints(names) == (0, 3, 5, 1, 6, 2, 4)
    assert mirror_joints(["l_hip", "spine"]) == (0, 1)  # a side without its mirror is its own


@pytest.mark.parametrize("name", SKELETON_NAMES)
def test_preset_sides_are_mirror_consistent(name):
    skel = get_skeleton(name)
    sides, mirror = skel.sides, skel.mirror_joints
    assert sides == joint_sides(skel.joint_names) and len(sides) == skel.num_joints
    assert sides.count(LEFT) == sides.count(RIGHT) > 5 and sides[skel.levels[0][0]] == CENTRE
    for j, side in enumerate(sides):
        m = mirror[j]
        assert mirror[m] == j
        if side == CENTRE:
            assert m == j, skel.joint_names[j]
        else:  # the presets name sides l_/r_: the mirror is the same name with the other letter
            assert (
                sides[m] == -side
                and skel.joint_names[m] == {"l": "r", "r": "l"}[skel.joint_names[j][0]] + (skel.joint_names[j][1:])
            )
            assert skel.parents[j] < 0 or sides[skel.parents[j]] in (side, CENTRE)  # a limb never crosses over
