"""One BVH file, one set of sides: what ``posecast render`` colours equals the page's ``sides`` of ``posecast view``."""

from __future__ import annotations

import numpy as np

from posecast.cli import main
from posecast.skeleton import CENTRE, LEFT, RIGHT

# (name, parent name, expected side): the naming schemes of BVH exporters mixed in one hierarchy
JOINTS = [
    ("Hips", None, CENTRE),
    ("LeftUpLeg", "Hips", LEFT),
    ("LeftLeg", "LeftUpLeg", LEFT),
    ("RightUpLeg", "Hips", RIGHT),
    ("RightLeg", "RightUpLeg", RIGHT),
    ("Spine", "Hips", CENTRE),
    ("lowerback", "Spine", CENTRE),
    ("lhipjoint", "lowerback", LEFT),
    ("rhipjoint", "lowerback", RIGHT),
    ("LHand", "lhipjoint", LEFT),
    ("RHand", "rhipjoint", RIGHT),
    ("mixamorig:LeftArm", "lowerback", LEFT),
    ("mixamorig:RightArm", "lowerback", RIGHT),
    ("Head", "lowerback", CENTRE),
]


def write_hierarchy(path, frames: int = 4):
    children = {}
    for name, parent, _ in JOINTS:
        children.setdefault(parent, []).append(name)
    lines, rng = ["HIERARCHY"], np.random.default_rng(0)

    def block(name, depth):
        pad = "  " * depth
        root = depth == 0
        lines.append(f"{pad}{'ROOT' if root else 'JOINT'} {name}")
        lines.append(pad + "{")
        lines.append(f"{pad}  OFFSET {' '.join(f'{v:.3f}' for v in ([0, 0, 0] if root else rng.normal(size=3)))}")
        channels = "6 Xposition Yposition Zposition" if root else "3"
        lines.append(f"{pad}  CHANNELS {channels} Zrotation Xrotation Yrotation")
        for child in children.get(name, []):
            block(child, depth + 1)
        lines.append(pad + "}")

    block("Hips", 0)
    values = rng.normal(scale=5.0, size=(frames, 3 + 3 * len(JOINTS)))
    lines += ["MOTION", f"Frames: {frames}", "Frame Time: 0.04"] + [" ".join(f"{v:.4f}" for v in row) for row in values]
    path.write_text("\n".join(lines) + "\n")
    return path


def test_render_colours_the_sides_the_page_shows(tmp_path, monkeypatch):
    import matplotlib.colors

    from posecast.viz import render as render_module
    from posecast.viz.view import page_data

    bvh = write_hierarchy(tmp_path / "mixed.bvh")
    coloured = {}  # bone child name → its colour in the PNG

    def spy(self, lines, color):
        original(self, lines, color)
        children = [j for j, p in enumerate(self.parents) if p >= 0]
        coloured["track"] = color
        coloured["bones"] = {j: matplotlib.colors.to_rgb(line.get_color()) for j, line in zip(children, lines)}

    original = render_module._Scene.set_color
    monkeypatch.setattr(render_module._Scene, "set_color", spy)
    assert main(["render", str(bvh), "--out", str(tmp_path / "mixed.png")]) == 0
    shade = {side: render_module._tint(coloured["track"], side) for side in (LEFT, CENTRE, RIGHT)}
    rendered = {j: next(s for s, rgb in shade.items() if np.allclose(rgb, c)) for j, c in coloured["bones"].items()}

    from posecast.evaluation.viewer import collect_view

    page = page_data(collect_view([bvh]))
    names, sides = page["skeleton"]["joints"], page["skeleton"]["sides"]
    expected = {name: side for name, _, side in JOINTS}
    assert dict(zip(names, sides)) == expected  # the page: every joint
    assert {names[j]: s for j, s in rendered.items()} == {n: s for n, s in expected.items() if n != "Hips"}  # bones


def test_render_shades_grow_lighter_from_left_through_centre_to_right():
    from posecast.viz.render import _tint

    left, centre, right = (min(_tint("tab:green", side)) for side in (LEFT, CENTRE, RIGHT))
    assert left < centre < right
