"""The preset skeletons come from ``skeletons.json`` in one loop: adding an entry there is the only step."""

from __future__ import annotations

import json
from importlib import resources

import numpy as np
import pytest

from posecast.errors import InputError
from posecast.skeleton import LEFT, RIGHT, SKELETON_NAMES, get_skeleton, skeletons_from_json
from posecast.skeleton import skeleton as skeleton_module


def package_json() -> dict:
    return json.loads((resources.files("posecast.skeleton") / "skeletons.json").read_text())


def toy_entry() -> dict:
    """A 5-joint preset in metres, given by rest locations; the thigh (hip → knee) is 0.5 m."""
    return {
        "joint_names": ["pelvis", "l_hip", "l_knee", "r_hip", "r_knee"],
        "parents": [-1, 0, 1, 0, 3],
        "rest_locations_m": [[0, 1, 0], [0.1, 1, 0], [0.1, 0.5, 0], [-0.1, 1, 0], [-0.1, 0.5, 0]],
        "units": {"joint_locations": "rest_locations_m", "thigh_joint": 2, "mm_per_value": 1000.0},
        "major_joints": [1, 2, 3, 4],
        "composition": "right",
        "used_joints_3d": [1, 2, 3, 4],
        "coinciding_joints": {"4": 2},
    }


def test_a_toy_entry_is_read_like_the_presets():
    toy = skeletons_from_json({"about": "…", "toy": toy_entry()})["toy"]
    assert toy.name == "toy" and toy.num_joints == 5 and toy.composition == "right"
    np.testing.assert_allclose(toy.offsets, [[0, 0, 0], [0.2, 0, 0], [0, -1, 0], [-0.2, 0, 0], [0, -1, 0]], atol=1e-12)
    assert toy.mm_per_unit == pytest.approx(500.0)
    assert toy.position_joints == (1, 2, 3, 4) and toy.coinciding == ((4, 2),)
    assert toy.sides == (0, LEFT, LEFT, RIGHT, RIGHT)


def test_adding_an_entry_to_the_package_json_is_the_only_step(monkeypatch):
    data = package_json()
    names = package_json_names()
    data["toy"] = toy_entry()
    text = json.dumps(data)

    class Files:  # resources.files("posecast.skeleton") with the extended JSON
        def joinpath(self, name):
            assert name == "skeletons.json"
            return self

        def read_text(self):
            return text

    skeleton_module._presets.cache_clear()
    monkeypatch.setattr(skeleton_module.resources, "files", lambda package: Files())
    try:
        assert list(SKELETON_NAMES) == [*names, "toy"] and "toy" in SKELETON_NAMES
        assert get_skeleton("toy").mm_per_unit == pytest.approx(500.0) and get_skeleton("toy").sides[1] == LEFT
    finally:
        skeleton_module._presets.cache_clear()
    monkeypatch.undo()
    assert "toy" not in SKELETON_NAMES
    with pytest.raises(InputError, match="unknown skeleton 'toy'"):
        get_skeleton("toy")


def package_json_names() -> list[str]:
    return [k for k, v in package_json().items() if isinstance(v, dict)]


def test_skeleton_names_are_the_json_entries_in_order():
    assert list(SKELETON_NAMES) == package_json_names() and len(SKELETON_NAMES) >= 3
    assert tuple(package_json_names()) == SKELETON_NAMES and SKELETON_NAMES[0] == "smpl"


@pytest.mark.parametrize("name", SKELETON_NAMES)
def test_presets_keep_their_numbers(name):
    """The thigh lengths of docs/skeletons.md#units (mm), and the stored offsets over them."""
    mm = {"smpl": 365.5595576006, "h36m": 442.894413, "cmu": 531.5601012362, "smpl_p3d0": 390.4337734121}
    mm |= {"humaneva15": 410.0, "h36m17": 443.0}  # nominal drawing poses: thighs of 41 cm and 443 mm
    skel, spec = get_skeleton(name), package_json()[name]
    assert skel.mm_per_unit == pytest.approx(mm[name], abs=1e-9)
    assert skel.joint_names == tuple(spec["joint_names"]) and skel.parents == tuple(spec["parents"])
    thigh = np.asarray(skel.offsets[spec["units"]["thigh_joint"]])
    assert np.linalg.norm(thigh) == pytest.approx(1.0, abs=1e-12)
    if "offsets" in spec["units"]:
        stored = np.asarray(spec[spec["units"]["offsets"]])
        np.testing.assert_allclose(np.asarray(skel.offsets) * skel.mm_per_unit, stored, atol=1e-9)


def test_each_preset_entry_has_the_fields_of_the_loop():
    for name in SKELETON_NAMES:
        spec = package_json()[name]
        assert {"joint_names", "parents", "major_joints", "composition", "units"} <= set(spec), name
        assert spec["composition"] in ("left", "right")


def test_a_subset_skeleton_keeps_its_source_through_its_dict_form():
    from posecast.skeleton import skeleton_from_dict

    h17 = get_skeleton("h36m17")
    again = skeleton_from_dict(h17.to_dict())
    assert again == h17 and again.subset_of == "h36m" and again.subset_joints == h17.subset_joints
    assert "subset_of" not in get_skeleton("humaneva15").to_dict()  # the others' dict form is as before
