"""Skeleton renders: PNG strip pixel size, GIF frame count, MP4 encoder detection, up-axis detection."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from matplotlib.image import imread
from PIL import Image

from posecast.errors import InputError
from posecast.rotations import expmap_to_rotmat
from posecast.skeleton import get_skeleton
from posecast.viz import render as render_module
from posecast.viz.render import (
    detect_up,
    positions_from_rotations,
    prediction_tracks,
    render,
    render_animation,
    render_strip,
)


def random_positions(skel, frames: int, seed: int) -> np.ndarray:
    expmap = torch.as_tensor(np.random.default_rng(seed).normal(scale=0.4, size=(frames, skel.num_major, 3)))
    return positions_from_rotations(expmap_to_rotmat(expmap), skel)


def test_positions_from_major_or_full_rotations():
    skel = get_skeleton("smpl")
    major = expmap_to_rotmat(torch.as_tensor(np.random.default_rng(0).normal(size=(3, skel.num_major, 3))))
    full = skel.full_from_major(major)
    np.testing.assert_allclose(positions_from_rotations(major, skel), positions_from_rotations(full, skel))
    moved = positions_from_rotations(full, skel, trans=np.ones((3, 3)))
    np.testing.assert_allclose(moved - 1, positions_from_rotations(full, skel))


def test_png_strip_has_the_expected_pixel_size(tmp_path):
    skel = get_skeleton("smpl")
    tracks = prediction_tracks(random_positions(skel, 7, 1), random_positions(skel, 7, 2))
    seed = random_positions(skel, 3, 3)
    # every=3 → frames 2, 5 and the last (6), after the seed column: 4 columns, 2 rows.
    path = render_strip(tmp_path / "strip.png", tracks, parents=skel.parents, seed=seed, every=3, panel_px=100, dpi=50)
    assert imread(path).shape[:2] == (2 * 100, 4 * 100)
    path = render_strip(
        tmp_path / "overlay.png", tracks, parents=skel.parents, layout="overlay", every=3, panel_px=80, dpi=40
    )
    assert imread(path).shape[:2] == (80, 3 * 80)  # no seed: frames 0, 3, 6


def test_gif_has_one_frame_per_seed_and_track_frame(tmp_path):
    skel = get_skeleton("h36m")
    tracks = prediction_tracks(random_positions(skel, 5, 4), random_positions(skel, 5, 5))
    seed = random_positions(skel, 2, 6)
    path = render(tmp_path / "anim.gif", tracks, parents=skel.parents, fps=25, seed=seed, panel_px=80, dpi=40)
    with Image.open(path) as gif:
        assert gif.n_frames == 2 + 5
        assert gif.size == (2 * 80, 80)


def test_mp4_needs_an_encoder(tmp_path, monkeypatch):
    skel = get_skeleton("smpl")
    tracks = {"sequence": random_positions(skel, 3, 7)}
    monkeypatch.setattr(render_module, "ffmpeg_path", lambda: None)
    with pytest.raises(InputError, match="ffmpeg"):
        render_animation(tmp_path / "a.mp4", tracks, parents=skel.parents, fps=30)


@pytest.mark.skipif(render_module.ffmpeg_path() is None, reason="no ffmpeg encoder (install ffmpeg or imageio-ffmpeg)")
def test_mp4_written_when_an_encoder_exists(tmp_path):
    skel = get_skeleton("smpl")
    path = render_animation(
        tmp_path / "a.mp4",
        {"sequence": random_positions(skel, 4, 8)},
        parents=skel.parents,
        fps=30,
        panel_px=80,
        dpi=40,
    )
    assert path.stat().st_size > 0


def test_render_rejects_bad_input(tmp_path):
    skel = get_skeleton("smpl")
    good = random_positions(skel, 4, 9)
    with pytest.raises(InputError, match="output must be"):
        render(tmp_path / "x.jpg", {"sequence": good}, parents=skel.parents, fps=30)
    with pytest.raises(InputError, match="differ in length"):
        render_strip(tmp_path / "x.png", prediction_tracks(good, good[:2]), parents=skel.parents)
    with pytest.raises(InputError, match="shape"):
        render_strip(tmp_path / "x.png", {"sequence": good[:, :5]}, parents=skel.parents)


def test_detect_up():
    eye = np.eye(3)[None].repeat(4, 0)
    assert detect_up(eye) == "+y"
    rx90 = np.array([[1, 0, 0], [0, 0, -1], [0, 1, 0]], dtype=float)  # turns +y into +z (column vectors)
    assert detect_up(rx90[None].repeat(4, 0)) == "+z"
    assert detect_up(rx90[None].repeat(4, 0), composition="left") == "-z"  # row vectors: yᵀ R = −z


def test_real_h36m_walking_stands_up_along_y(h36m_dir):
    from posecast.data.formats import read_h36m

    motion = read_h36m(h36m_dir / "S5" / "walking_1.npz")
    skel = get_skeleton("h36m")
    local = expmap_to_rotmat(torch.as_tensor(motion.expmap[100:200], dtype=torch.float64))
    assert detect_up(local[:, 0].numpy(), composition="left") == "+y"
    pos = positions_from_rotations(local, skel)
    head, foot = skel.joint_names.index("head"), skel.joint_names.index("r_foot")
    assert (pos[:, head, 1] - pos[:, foot, 1]).min() > 2.5  # head ~3 thigh lengths above the foot


def test_camera_looks_across_the_motion():
    from posecast.viz.render import motion_azimuth

    t = np.linspace(0, 2 * np.pi, 40)[:, None]
    base = np.zeros((40, 3, 3))
    # +y up data: x is the body's left, z its front (plot y is −z). A swing along the front axis
    # (z) is seen from the side (azimuth near 0° or 180°, turned at most 25° towards the front).
    swing = base.copy()
    swing[:, 2, 2] = np.sin(t[:, 0])
    azim = motion_azimuth({"a": swing})
    assert min(abs(((azim - a + 180) % 360) - 180) for a in (0.0, -180.0)) <= 25.0 + 1e-9
    sideways = base.copy()
    sideways[:, 2, 0] = np.sin(t[:, 0])  # along the body's left–right axis: seen from the front (−90°), turned to −70°
    assert abs(motion_azimuth({"a": sideways}) - (-70.0)) < 1e-6
    assert abs(motion_azimuth({"a": swing}) - (-25.0)) < 1e-6  # from the side (0°), turned 25° towards the front
    assert motion_azimuth({"a": base}) == -70.0  # no motion: the default view


def test_right_limbs_are_a_light_tint_and_the_legend_says_so(tmp_path):
    from matplotlib.image import imread

    from posecast.skeleton import LEFT, RIGHT, get_skeleton
    from posecast.viz.colors import track_colors
    from posecast.viz.render import SIDE_LEGEND, RenderStyle, _Scene, _tint, render_strip

    smpl = get_skeleton("smpl")
    rng = np.random.default_rng(0)
    pose = np.asarray(smpl.offsets)  # any (T, J, 3) positions will do for the colours
    tracks = {"prediction": np.cumsum(pose[None] + 0.01 * rng.normal(size=(4, 24, 3)), axis=1)}
    scene = _Scene(tracks, parents=smpl.parents, seed=None, style=RenderStyle(joint_names=smpl.joint_names))
    right = [
        smpl.joint_names[j]
        for j, p in enumerate(smpl.parents)
        if p >= 0 and scene.bone_sides[len([q for q in smpl.parents[:j] if q >= 0])] == RIGHT
    ]
    assert right and all(name.startswith("r_") for name in right)
    assert _tint("tab:orange", RIGHT) != _tint("tab:orange", LEFT) and min(_tint("tab:orange", RIGHT)) > min(
        _tint("tab:orange", LEFT)
    )
    out = render_strip(tmp_path / "s.png", tracks, parents=smpl.parents, every=2, joint_names=smpl.joint_names)
    image = imread(out)[..., :3]
    drawn = track_colors(["prediction"])["prediction"]  # the first model's colour of the palette
    for side in (LEFT, RIGHT):
        colour = np.array(_tint(drawn, side))
        assert (np.abs(image - colour).max(axis=-1) < 0.02).any(), side  # both shades are drawn
    assert SIDE_LEGEND.startswith("left limbs")
