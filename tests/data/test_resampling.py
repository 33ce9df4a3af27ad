"""Frame-rate changes: integer strides, the 1e-3 tolerance, and slerp for other ratios."""

from __future__ import annotations

import numpy as np
import pytest
import roma
import torch

from posecast.data.motion import Motion
from posecast.data.resampling import integer_stride, resample_motion, resample_times, slerp_expmap


def _motion(rng, frames: int, fps: float, joints: int = 4) -> Motion:
    t = np.arange(frames)[:, None, None] / fps
    expmap = 0.8 * np.sin(2 * np.pi * 0.5 * t + rng.uniform(0, 6, size=(1, joints, 3)))
    return Motion(expmap=expmap, trans=np.cumsum(np.ones((frames, 3)), axis=0), fps=fps, skeleton="smpl")


@pytest.mark.parametrize(
    ("src", "dst", "stride"),
    [(120, 60, 2), (120.00005, 60, 2), (240, 60, 4), (60, 60, 1), (100, 60, None), (59.94, 60, None), (30, 60, None)],
)
def test_integer_stride(src, dst, stride):
    assert integer_stride(src, dst) == stride


def test_stride_keeps_raw_values(rng):
    m = _motion(rng, 11, 120.00005)
    out = resample_motion(m, 60.0)
    assert out.fps == 60.0 and out.num_frames == 6
    np.testing.assert_array_equal(out.expmap, m.expmap[::2])
    np.testing.assert_array_equal(out.trans, m.trans[::2])


def test_resample_times_100_to_60():
    # 100 fps, 11 frames span 0.1 s → 60 fps frames at 0, 1/60, …, 6/60 → source positions k·5/3
    np.testing.assert_allclose(resample_times(11, src_fps=100, dst_fps=60), np.arange(7) * 5 / 3)


def test_slerp_100_to_60_matches_roma(rng):
    m = _motion(rng, 21, 100.0)
    out = resample_motion(m, 60.0)
    assert out.num_frames == 13 and out.meta["resampling"].startswith("slerp")
    # frame k of the output lies between source frames floor(5k/3) and +1; compare one with roma's slerp
    k = 4
    pos = k * 5 / 3
    i, w = int(np.floor(pos)), pos - np.floor(pos)
    q0 = roma.rotvec_to_unitquat(torch.from_numpy(m.expmap[i]).double())
    q1 = roma.rotvec_to_unitquat(torch.from_numpy(m.expmap[i + 1]).double())
    expected = roma.unitquat_to_rotmat(roma.unitquat_slerp(q0, q1, torch.tensor([w], dtype=torch.float64))[0])
    got = roma.rotvec_to_rotmat(torch.from_numpy(out.expmap[k]).double())
    torch.testing.assert_close(got, expected, atol=1e-5, rtol=0)
    np.testing.assert_allclose(out.trans[:, 0], 1 + np.arange(13) * 5 / 3, atol=1e-5)  # linear translation


def test_slerp_exact_at_source_frames_and_shortest_arc():
    a = np.array([[[0.0, 0.0, 3.0]]])  # angle 3 rad about z
    b = np.array([[[0.0, 0.0, -3.0]]])  # -3 rad: 0.28 rad away the short way round, through π
    mid = slerp_expmap(np.concatenate([a, b]), np.array([0.0, 0.5, 1.0]))
    r = roma.rotvec_to_rotmat(torch.from_numpy(mid).double())
    torch.testing.assert_close(r[0], roma.rotvec_to_rotmat(torch.from_numpy(a[0]).double()), atol=1e-6, rtol=0)
    angle = np.linalg.norm(mid[1, 0])
    np.testing.assert_allclose(angle, np.pi, atol=1e-5)  # halfway along the short arc is the π rotation


def test_resampling_says_the_stride_and_the_source_length(rng):
    m = _motion(rng, 41, 240.0)
    half = resample_motion(m, 120.0)
    quarter = resample_motion(half, 60.0)  # a stride of a stride: every 4th source frame
    assert [(x.meta["stride"], x.meta["source_frames"]) for x in (half, quarter)] == [(2, 41), (4, 41)]
    np.testing.assert_array_equal(quarter.expmap, m.expmap[::4])
    slerped = resample_motion(_motion(rng, 21, 100.0), 60.0)
    assert (slerped.meta["stride"], slerped.meta["source_frames"]) == (None, 21)  # interpolated: no stride
