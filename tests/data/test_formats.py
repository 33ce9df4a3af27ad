"""Readers: each format on tiny files, the bad-input rules, and a few real files where present."""

from __future__ import annotations

import numpy as np
import pytest

from posecast.data.datasets import read_motion
from posecast.data.formats import parse_h36m_name, read_amass, read_cmu, read_h36m, read_h36m_rows
from posecast.errors import InputError


# --- H3.6M --------------------------------------------------------------------------------
def test_h36m_txt_and_npz_agree_and_downsample(tmp_path, rng, files):
    table = files.smooth(rng, 101, 99)
    txt = files.txt(tmp_path / "S5" / "walking_1.txt", table)
    npz = files.npz(tmp_path / "npz" / "S5" / "walking_1.npz", expmap=table)
    a, b = read_h36m(txt), read_h36m(npz)
    assert a.expmap.shape == (51, 32, 3) and a.fps == 25.0 and a.skeleton == "h36m"
    np.testing.assert_allclose(a.expmap, b.expmap, atol=1e-6)
    # joint j at columns 3+3j … 3+3j+2 of the even frames
    np.testing.assert_allclose(b.expmap[3, 7], table[6, 3 + 21 : 3 + 24])
    np.testing.assert_allclose(b.trans, table[::2, :3])
    np.testing.assert_array_equal(read_h36m_rows(npz), table[::2])
    assert read_h36m(npz, downsample=False).num_frames == 101
    assert a.meta["subject"] == 5 and a.meta["action"] == "walking" and a.meta["subaction"] == 1


def test_h36m_names():
    assert parse_h36m_name("x/S11/walkingtogether_2.txt") == {
        "subject": 11,
        "action": "walkingtogether",
        "subaction": 2,
        "name": "S11/walkingtogether_2",
    }
    with pytest.raises(InputError, match="unknown H3.6M action 'dancing'"):
        parse_h36m_name("S1/dancing_1.txt")
    with pytest.raises(InputError, match="not an H3.6M file name"):
        parse_h36m_name("walking_1.txt")


@pytest.mark.parametrize("suffix", [".txt", ".npz"])
def test_wrong_column_count(tmp_path, rng, suffix, files):
    table = files.smooth(rng, 10, 98)
    path = tmp_path / "S1" / f"eating_1{suffix}"
    files.txt(path, table) if suffix == ".txt" else files.npz(path, expmap=table)
    with pytest.raises(InputError, match=r"eating_1.*expected 99 values a frame, got 98"):
        read_h36m(path)


def test_ragged_text_and_nan(tmp_path, rng, files):
    path = tmp_path / "S1" / "eating_1.txt"
    path.parent.mkdir(parents=True)
    path.write_text("0," * 98 + "0\n" + "0," * 97 + "0\n")
    with pytest.raises(InputError, match="eating_1.txt: malformed text table"):
        read_h36m(path)
    table = files.smooth(rng, 10, 99)
    table[4, 50] = np.nan
    table[6, 2] = np.inf
    files.npz(path.with_suffix(".npz"), expmap=table)
    with pytest.raises(InputError, match=r"eating_1.npz: 2 non-finite values \(NaN/Inf\), first at frame 4"):
        read_h36m_rows(path.with_suffix(".npz"), downsample=False)


def test_missing_file_and_unknown_dataset(tmp_path):
    with pytest.raises(InputError, match="file not found"):
        read_h36m(tmp_path / "S1" / "walking_1.txt")
    with pytest.raises(InputError, match="file not found"):
        read_amass(tmp_path / "a.npz")
    with pytest.raises(InputError, match="unknown dataset 'foo'"):
        read_motion(tmp_path / "a.npz", dataset="foo")
    (tmp_path / "S1").mkdir()
    (tmp_path / "S1" / "walking_1.npz").write_bytes(b"not a zip")
    with pytest.raises(InputError, match="cannot read npz"):
        read_h36m(tmp_path / "S1" / "walking_1.npz")
    empty = tmp_path / "S1" / "walking_2.txt"
    empty.write_text("")
    with pytest.raises(InputError, match="no frames"):
        read_h36m(empty)


# --- CMU ----------------------------------------------------------------------------------
def test_cmu_txt_and_npz(tmp_path, rng, files):
    table = files.smooth(rng, 25, 117)
    txt = files.txt(tmp_path / "test" / "walking" / "walking_1.txt", table)
    npz = files.npz(tmp_path / "test" / "walking" / "walking_1.npz", expmap=table)
    a, b = read_cmu(txt), read_cmu(npz)
    assert a.expmap.shape == (13, 38, 3) and a.skeleton == "cmu" and a.fps == 60.0
    np.testing.assert_allclose(a.expmap, b.expmap, atol=1e-6)
    np.testing.assert_allclose(b.expmap[:, 37], table[::2, 114:117])
    assert a.meta["action"] == "walking" and a.meta["split"] == "test"
    files.npz(tmp_path / "bad.npz", expmap=files.smooth(rng, 5, 99))
    with pytest.raises(InputError, match="expected 117 values a frame, got 99"):
        read_cmu(tmp_path / "bad.npz")


# --- AMASS --------------------------------------------------------------------------------
@pytest.mark.parametrize("gender", [np.array("female"), np.array(b"male")])
def test_amass_official(tmp_path, rng, gender, files):
    poses = files.smooth(rng, 240, 156).astype(np.float64)
    trans = files.smooth(rng, 240, 3)
    path = files.npz(
        tmp_path / "s_poses.npz",
        poses=poses,
        trans=trans,
        betas=np.zeros(16),
        gender=gender,
        mocap_framerate=np.array(120.0),
    )
    m = read_amass(path)
    assert m.expmap.shape == (120, 24, 3) and m.fps == 60.0 and m.skeleton == "smpl"
    np.testing.assert_allclose(m.expmap[:, :22].reshape(120, 66), poses[::2, :66], atol=1e-6)
    assert not m.expmap[:, 22:].any()  # hands are the identity
    np.testing.assert_allclose(m.trans, trans[::2])
    assert m.meta["gender"] == ("female" if gender.dtype.kind == "U" else "male")  # str and bytes both decoded
    assert m.meta["source_fps"] == 120.0


def test_amass_body66_fps_argument(tmp_path, rng, files):
    poses = files.smooth(rng, 300, 66)
    npz = files.npz(tmp_path / "a.npz", poses=poses)
    txt = files.txt(tmp_path / "a.txt", poses)
    assert read_amass(npz).num_frames == 150  # default 120 Hz source
    assert read_amass(npz, fps=240.0).num_frames == 75
    np.testing.assert_allclose(read_amass(txt).expmap, read_amass(npz).expmap, atol=1e-6)
    files.npz(tmp_path / "b.npz", poses=files.smooth(rng, 30, 65))
    with pytest.raises(InputError, match="expected 66, 72, 156 or 165 values a frame"):
        read_amass(tmp_path / "b.npz")
    files.npz(tmp_path / "c.npz", expmap=poses)
    with pytest.raises(InputError, match="no array 'poses'"):
        read_amass(tmp_path / "c.npz")


# --- real data (skipped where absent) -----------------------------------------------------
@pytest.mark.data
def test_real_h36m_s5_walking(h36m_dir):
    a = read_h36m(h36m_dir / "S5" / "walking_1.npz")
    b = read_h36m(h36m_dir / "S5" / "walking_2.npz")
    assert (a.num_frames, b.num_frames) == (1500, 1261)  # ceil(3000 / 2), ceil(2521 / 2)
    assert np.abs(a.expmap).max() < np.pi


@pytest.mark.data
def test_real_amass_samples(datasets_dir):
    folder = datasets_dir / "amass_samples"
    if not folder.is_dir():
        pytest.skip(f"{folder} not found")
    lengths = {p.name: read_amass(p).num_frames for p in sorted(folder.glob("*.npz"))}
    # 500, 601 frames at 120 Hz; 235 frames at 120.00005 Hz count as an integer ratio (stride 2)
    assert sorted(lengths.values()) == [118, 250, 301]
    dmpl = read_amass(folder / "amass__support_data__github_data__dmpl_sample.npz")
    assert dmpl.meta["gender"] == "female" and dmpl.meta["resampling"] == "stride 2"


@pytest.mark.data
def test_real_cmu_and_accad(datasets_dir):
    cmu = datasets_dir / "cmu_expmap" / "test" / "walking" / "walking_1.npz"
    accad = datasets_dir / "amass_accad_body66" / "train" / "Male2Walking_c3d" / "Male2Walking_c3d_3.npz"
    if not cmu.is_file() or not accad.is_file():
        pytest.skip("cmu_expmap or amass_accad_body66 copy not found")
    assert read_cmu(cmu).expmap.shape == (180, 38, 3)  # 359 frames, every 2nd
    assert read_amass(accad).expmap.shape == (348, 24, 3)  # 696 frames at 120 Hz
