"""The prepared store: round trip, vectorized gather, atomic writes."""

from __future__ import annotations

import json
import stat

import numpy as np
import pytest

from posecast.data.motion import Motion
from posecast.data.store import MotionStore, StoreWriter
from posecast.errors import InputError


def _motions(rng, lengths, joints=5, trans=True):
    return [
        Motion(
            expmap=rng.normal(size=(n, joints, 3)),
            trans=rng.normal(size=(n, 3)) if trans else None,
            fps=25.0,
            skeleton="h36m",
        )
        for n in lengths
    ]


def _write(path, motions, splits=None):
    with StoreWriter(path, dataset="toy", skeleton="h36m", fps=25.0, split_aliases={"validation": "test"}) as w:
        for i, m in enumerate(motions):
            w.add(
                m,
                name=f"seq{i}",
                split=(splits or ["train", "test"])[i % len(splits or ["train", "test"])],
                action="walk",
                subject=i,
            )
    return MotionStore.open(path)


def test_round_trip(tmp_path, rng):
    motions = _motions(rng, [7, 12, 5])
    store = _write(tmp_path / "store", motions)
    assert len(store) == 3 and store.fps == 25.0 and store.skeleton == "h36m" and store.num_joints == 5
    assert isinstance(store.all_poses, np.memmap)
    for rec, m in zip(store.sequences(), motions):
        np.testing.assert_array_equal(store.poses(rec), m.expmap)
        np.testing.assert_array_equal(store.trans(rec), m.trans)
    assert [r.name for r in store.sequences("train")] == ["seq0", "seq2"]
    assert store.sequences("validation") == store.sequences("test")  # the alias
    np.testing.assert_array_equal(store.lengths, [7, 12, 5])
    index = json.loads((tmp_path / "store" / "index.json").read_text())
    assert index["format_version"] == 1 and index["num_frames"] == 24
    assert index["sequences"][1]["start"] == 7 and index["sequences"][1]["subject"] == 1


def test_gather_equals_naive_slicing(tmp_path, rng):
    store = _write(tmp_path / "store", _motions(rng, [30, 12, 20]))
    ids = np.array([0, 2, 1, 0, 2])
    starts = np.array([0, 10, 2, 25, 0])
    got = store.gather(ids, starts, 5)
    expected = np.stack([store.poses(int(i))[s : s + 5] for i, s in zip(ids, starts)])
    assert got.shape == (5, 5, 5, 3) and got.dtype == np.float32
    np.testing.assert_array_equal(got, expected)
    by_record = store.gather(store.sequences()[:2], np.array([1, 1]), 3)  # records work as ids
    np.testing.assert_array_equal(by_record, store.gather([0, 1], [1, 1], 3))
    with pytest.raises(ValueError, match="leaves sequence 1 of length 12"):
        store.gather([1], [8], 5)
    with pytest.raises(ValueError, match="leaves sequence"):
        store.gather([0], [-1], 5)


def test_sequences_without_trans(tmp_path, rng):
    store = _write(tmp_path / "store", _motions(rng, [4, 4], trans=False))
    assert store.all_trans is None and store.trans(0) is None
    assert not (tmp_path / "store" / "trans.npy").exists()


def test_failed_write_keeps_old_store(tmp_path, rng):
    path = tmp_path / "store"
    old = _write(path, _motions(rng, [6, 6]))
    before = np.array(old.all_poses)
    with pytest.raises(RuntimeError), StoreWriter(path, dataset="toy", skeleton="h36m", fps=25.0) as w:
        w.add(_motions(rng, [9])[0], name="new", split="train")
        raise RuntimeError("conversion failed half way")
    again = MotionStore.open(path)
    np.testing.assert_array_equal(again.all_poses, before)
    assert [p.name for p in tmp_path.iterdir()] == ["store"]  # no temporary folder left
    new = _write(path, _motions(rng, [3]))  # a successful write replaces it
    assert len(new) == 1 and sorted(p.name for p in tmp_path.iterdir()) == ["store"]


def test_preparing_again_keeps_the_modes_of_the_store_it_replaces(tmp_path, rng):
    path = tmp_path / "store"
    _write(path, _motions(rng, [6, 6]))
    path.chmod(0o700)
    for name in ("index.json", "poses.npy", "trans.npy"):
        (path / name).chmod(0o600)
    _write(path, _motions(rng, [5, 7]))
    modes = {p.name: stat.S_IMODE(p.stat().st_mode) for p in [path, *path.iterdir()]}
    assert modes == {"store": 0o700, "index.json": 0o600, "poses.npy": 0o600, "trans.npy": 0o600}


def test_writer_refuses_other_folders_and_mismatches(tmp_path, rng):
    other = tmp_path / "mine"
    other.mkdir()
    (other / "notes.txt").write_text("keep me")
    with pytest.raises(InputError, match="not a posecast store"):
        StoreWriter(other, dataset="toy", skeleton="h36m", fps=25.0)
    with StoreWriter(tmp_path / "s", dataset="toy", skeleton="h36m", fps=25.0) as w:
        with pytest.raises(ValueError, match="motion at 60 fps, store at 25 fps"):
            w.add(Motion(expmap=np.zeros((3, 5, 3)), trans=None, fps=60.0, skeleton="h36m"), name="x", split="train")
        w.add(_motions(rng, [3])[0], name="a", split="train")
        with pytest.raises(InputError, match="4 joints, the other sequences have 5"):
            w.add(Motion(expmap=np.zeros((3, 4, 3)), trans=None, fps=25.0, skeleton="h36m"), name="b", split="train")


def test_open_errors(tmp_path):
    with pytest.raises(InputError, match="not a prepared store"):
        MotionStore.open(tmp_path)
    (tmp_path / "index.json").write_text('{"format_version": 99}')
    with pytest.raises(InputError, match="store format 99"):
        MotionStore.open(tmp_path)


def test_records_keep_the_readers_source_rate_stride_and_length(tmp_path, rng):
    moved, plain = _motions(rng, [6, 4])
    moved.meta.update(source_fps=120, stride=4, source_frames=24, subject="not a source field")
    store = _write(tmp_path / "store", [moved, plain])
    assert [(r.source_fps, r.stride, r.source_frames) for r in store.records] == [(120.0, 4, 24), (None, None, None)]
    assert isinstance(store.records[0].source_fps, float)
    record = json.loads((tmp_path / "store" / "index.json").read_text())["sequences"][0]
    assert (record["source_fps"], record["stride"], record["source_frames"]) == (120.0, 4, 24)


def test_a_store_written_before_the_source_fields_still_loads(tmp_path, rng):
    motions = _motions(rng, [7, 5])
    _write(tmp_path / "store", motions)
    index_file = tmp_path / "store" / "index.json"
    index = json.loads(index_file.read_text())
    for record in index["sequences"]:  # as StoreWriter wrote them before: no source fields
        for key in ("source_fps", "stride", "source_frames"):
            record.pop(key)
    index_file.write_text(json.dumps(index))
    store = MotionStore.open(tmp_path / "store")
    assert [(r.source_fps, r.stride, r.source_frames) for r in store.records] == [(None, None, None)] * 2
    np.testing.assert_array_equal(store.poses(1), motions[1].expmap)


@pytest.mark.parametrize(
    ("key", "value", "problem"),
    [
        ("stride", 0, "stride must be a positive int or null"),
        ("stride", 2.5, "stride must be a positive int or null"),
        ("source_frames", "400", "source_frames must be a positive int or null"),
        ("source_fps", -120.0, "source_fps must be a positive float or null"),
        ("source_fps", True, "source_fps must be a positive float or null"),
    ],
)
def test_a_damaged_source_field_is_refused_on_open(tmp_path, rng, key, value, problem):
    _write(tmp_path / "store", _motions(rng, [7, 5]))
    index_file = tmp_path / "store" / "index.json"
    index = json.loads(index_file.read_text())
    index["sequences"][1][key] = value
    index_file.write_text(json.dumps(index))
    with pytest.raises(InputError, match=rf"index.json: sequence 1 \(seq1\): {problem}"):
        MotionStore.open(tmp_path / "store")


def test_pose_values_say_what_the_store_holds_and_old_stores_hold_exp_maps(tmp_path, rng):
    store = _write(tmp_path / "old", _motions(rng, [4]))
    assert store.pose_values == "expmap" and not store.holds_positions
    store.require_expmap("a reader")  # nothing to refuse
    index_file = tmp_path / "old" / "index.json"
    index = json.loads(index_file.read_text())
    del index["pose_values"]  # a store written before the field: exp-maps, as then
    index_file.write_text(json.dumps(index))
    assert MotionStore.open(tmp_path / "old").pose_values == "expmap"
    index["pose_values"] = "quaternions"
    index_file.write_text(json.dumps(index))
    with pytest.raises(InputError, match="index.json: 'pose_values' must be one of"):
        MotionStore.open(tmp_path / "old")

    positions = Motion(expmap=rng.normal(size=(6, 5, 3)), trans=None, fps=25.0, skeleton="h36m", values="positions")
    with StoreWriter(tmp_path / "new", dataset="toy", skeleton="h36m", fps=25.0, pose_values="positions") as w:
        w.add(positions, name="p", split="test")
        with pytest.raises(ValueError, match="a motion of expmap, the store holds positions"):
            w.add(_motions(rng, [3])[0], name="q", split="test")
    store = MotionStore.open(tmp_path / "new")
    assert store.pose_values == "positions" and store.holds_positions
    np.testing.assert_array_equal(store.poses(0), positions.expmap)
    with pytest.raises(InputError, match=r"new: holds joint positions in metres .* not the exp-maps a reader reads"):
        store.require_expmap("a reader")
