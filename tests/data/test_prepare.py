"""``posecast prepare``: tiny raw folders of every dataset, bad input, and the real ACCAD subset."""

from __future__ import annotations

import numpy as np
import pytest

from posecast.cli import main
from posecast.data.datasets import get_dataset
from posecast.data.formats import read_amass, read_cmu, read_h36m
from posecast.data.prepare import find_motion_files, prepare
from posecast.data.store import MotionStore


def test_prepare_h36m_cli(tiny_h36m, tmp_path, capsys):
    out = tmp_path / "store"
    assert main(["prepare", "h36m", "--raw", str(tiny_h36m), "--out", str(out), "--no-progress"]) == 0
    assert "8 sequences" in capsys.readouterr().out
    store = MotionStore.open(out)
    assert store.fps == 25.0 and store.skeleton == "h36m" and store.num_joints == 32
    assert {r.subject for r in store.sequences("train")} == {1} and {r.subject for r in store.sequences("test")} == {5}
    assert store.sequences("validation") == store.sequences("test")  # docs/datasets.md#h36m: subject 5 for both
    rec = next(r for r in store.sequences() if r.name == "S5/walking_2")
    assert (rec.action, rec.subaction, rec.source) == ("walking", 2, "S5/walking_2.npz")
    motion = read_h36m(tiny_h36m / "S5" / "walking_2.npz")
    np.testing.assert_array_equal(store.poses(rec), motion.expmap)
    np.testing.assert_array_equal(store.trans(rec), motion.trans)


def test_prepare_cmu_and_amass(tiny_cmu, tiny_amass, tmp_path):
    cmu = MotionStore.open(prepare("cmu", raw=tiny_cmu, out=tmp_path / "cmu", progress=False).out)
    assert cmu.fps == 60.0 and cmu.skeleton == "cmu" and cmu.num_joints == 38
    assert len(cmu.sequences("train")) == 5 and len(cmu.sequences("test")) == 2
    assert {r.action for r in cmu.sequences("train")} == {"walking", "running", "soccer"}
    report = prepare("amass", raw=tiny_amass, out=tmp_path / "amass", progress=False)
    amass = MotionStore.open(report.out)
    assert report.dropped_short == 1 and amass.fps == 60.0 and amass.num_joints == 24
    assert {r.split for r in amass.sequences() if r.name.startswith("test/")} == {"test"}
    assert all(r.split in ("train", "validation") for r in amass.sequences() if r.name.startswith("train/"))
    rec = amass.sequences()[0]
    np.testing.assert_array_equal(amass.poses(rec), read_amass(tiny_amass / rec.source).expmap)
    again = prepare("amass", raw=tiny_amass, out=tmp_path / "amass2", progress=False)
    assert [r.split for r in MotionStore.open(again.out).sequences()] == [r.split for r in amass.sequences()]


@pytest.mark.parametrize(
    ("dataset", "raw", "source_fps", "stride", "store_fps"),
    [
        ("h36m", "tiny_h36m", 50.0, 2, 25.0),
        ("cmu", "tiny_cmu", 120.0, 2, 60.0),
        ("amass", "tiny_amass", 120.0, 2, 60.0),
    ],
)
def test_each_record_keeps_its_files_rate_stride_and_length(
    dataset, raw, source_fps, stride, store_fps, request, tmp_path
):
    raw = request.getfixturevalue(raw)
    report = prepare(dataset, raw=raw, out=tmp_path / "store", progress=False)
    store = MotionStore.open(report.out)
    for record in store.records:
        motion = get_dataset(dataset).reader(raw / record.source)
        raw_frames = motion.meta["source_frames"]
        assert (record.source_fps, record.stride, record.source_frames) == (source_fps, stride, raw_frames)
        assert record.length == len(range(0, raw_frames, stride))  # every stride-th frame of the file
    assert store.fps == store_fps == source_fps / stride
    assert f"source rates: {source_fps:g} Hz ×{len(store)} (stride {stride}) -> {store_fps:g} fps" in report.lines()


def test_h36m_and_cmu_readers_say_their_files_rate(tmp_path, rng, files):
    h36m = read_h36m(files.txt(tmp_path / "S5" / "walking_1.txt", files.smooth(rng, 101, 99)))
    cmu = read_cmu(files.txt(tmp_path / "test" / "walking" / "walking_1.txt", files.smooth(rng, 25, 117)))
    assert {k: h36m.meta[k] for k in ("source_fps", "stride", "source_frames")} == {
        "source_fps": 50.0,
        "stride": 2,
        "source_frames": 101,
    }
    assert (h36m.num_frames, h36m.fps, cmu.num_frames, cmu.fps) == (51, 25.0, 13, 60.0)
    assert (cmu.meta["source_fps"], cmu.meta["stride"], cmu.meta["source_frames"]) == (120.0, 2, 25)
    full = read_cmu(tmp_path / "test" / "walking" / "walking_1.txt", downsample=False)
    assert (full.num_frames, full.fps, full.meta["stride"]) == (25, 120.0, 1)


def test_prepare_amass_with_split_lists(tmp_path, files, rng):
    raw = tmp_path / "AMASS"
    for name in ("Walk B10", "Run C3", "Jump A1"):
        files.npz(
            raw / "ACCAD" / "Male1_c3d" / f"{name}_poses.npz",
            poses=files.smooth(rng, 400, 156),
            trans=files.smooth(rng, 400, 3),
            mocap_framerate=np.array(120.0),
            gender=np.array("male"),
        )
    lists = tmp_path / "lists"
    lists.mkdir()
    (lists / "training_fnames.txt").write_text("ACCAD/Male1_c3dWalk_SB_B10_dynamics.pkl\n")
    (lists / "test_fnames.txt").write_text("ACCAD/Male1_c3dRun_SB_C3_dynamics.pkl\n")
    report = prepare("amass", raw=raw, out=tmp_path / "s", splits=lists, progress=False)
    store = MotionStore.open(report.out)
    assert report.unmatched == 1 and {r.name.split("/")[-1]: r.split for r in store.sequences()} == {
        "Run C3_poses": "test",
        "Walk B10_poses": "train",
    }
    assert store.trans(0) is not None


def test_txt_preferred_over_npz_copy(tmp_path, files, rng):
    table = files.smooth(rng, 20, 99)
    files.txt(tmp_path / "S1" / "walking_1.txt", table)
    files.npz(tmp_path / "S1" / "walking_1.npz", expmap=table)
    (tmp_path / "README.md").write_text("not motion")
    (tmp_path / "LICENSE.txt").write_text("not motion either")
    assert [p.name for p in find_motion_files(tmp_path)] == ["walking_1.txt"]


def test_bad_input_exits_2_and_keeps_the_store(tiny_h36m, tmp_path, capsys, files, rng):
    out = tmp_path / "store"
    assert main(["prepare", "h36m", "--raw", str(tiny_h36m), "--out", str(out), "--no-progress"]) == 0
    before = np.array(MotionStore.open(out).all_poses)
    capsys.readouterr()
    bad = files.smooth(rng, 30, 99)
    bad[3, 10] = np.nan
    files.npz(tiny_h36m / "S6" / "posing_1.npz", expmap=bad)
    assert main(["prepare", "h36m", "--raw", str(tiny_h36m), "--out", str(out), "--no-progress"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "posing_1.npz: 1 non-finite values (NaN/Inf), first at frame 3" in err
    np.testing.assert_array_equal(MotionStore.open(out).all_poses, before)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["h36m_raw", "store"]  # no temporary folder left

    files.npz(tiny_h36m / "S6" / "posing_1.npz", expmap=files.smooth(rng, 30, 90))
    assert main(["prepare", "h36m", "--raw", str(tiny_h36m), "--out", str(out)]) == 2
    assert "expected 99 values a frame, got 90" in capsys.readouterr().err
    assert main(["prepare", "mocap", "--raw", str(tiny_h36m), "--out", str(out)]) == 2
    assert "unknown dataset 'mocap'" in capsys.readouterr().err
    (tmp_path / "empty").mkdir()
    assert main(["prepare", "cmu", "--raw", str(tmp_path / "empty"), "--out", str(out)]) == 2
    assert "no motion files" in capsys.readouterr().err
    assert main(["prepare", "cmu", "--raw", str(tmp_path / "missing"), "--out", str(out)]) == 2
    assert "raw data folder not found" in capsys.readouterr().err
    np.testing.assert_array_equal(MotionStore.open(out).all_poses, before)


@pytest.mark.data
def test_prepare_real_accad(datasets_dir, tmp_path):
    raw = datasets_dir / "amass_accad_body66"
    if not raw.is_dir():
        pytest.skip(f"{raw} not found")
    report = prepare("amass", raw=raw, out=tmp_path / "accad", progress=False)
    store = MotionStore.open(report.out)
    assert report.files == 247 and len(store) + report.dropped_short == 247
    assert store.lengths.min() >= 180 and store.num_joints == 24
    assert {r.split for r in store.sequences() if r.source.startswith("test/")} == {"test"}
    assert len(store.sequences("validation")) > 0
    assert int(store.lengths.sum()) == store.all_poses.shape[0]


@pytest.mark.slow
@pytest.mark.data
def test_prepare_real_h36m_full(h36m_dir, tmp_path):
    report = prepare("h36m", raw=h36m_dir, out=tmp_path / "h36m", progress=False)
    store = MotionStore.open(report.out)
    assert len(store) == 190 and len(store.sequences("test")) == 24
    walking = {r.subaction: r.length for r in store.sequences("test") if r.action == "walking"}
    assert walking == {1: 1500, 2: 1261}
