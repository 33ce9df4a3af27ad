"""VideoPose3D's positions files (HumanEva-I, Human3.6M): a restricted unpickler, the protocol's subjects,
exclusions and 75-frame rule, the file's order kept as the store's record order, positions stores."""

from __future__ import annotations

import hashlib
import os
from collections import Counter

import numpy as np
import pytest
from torch.testing import assert_close

from posecast.data.formats.videopose3d import (
    H36M_POSITIONS_FILE,
    HUMANEVA_FILE,
    read_positions_3d,
    read_positions_motions,
)
from posecast.data.normalization import fit_normalizer
from posecast.data.prepare import prepare
from posecast.data.store import MotionStore
from posecast.data.windows import dlow_windows
from posecast.errors import InputError
from posecast.evaluation.samples import protocol_samples
from posecast.skeleton import get_skeleton

HUMANEVA_TEST_FINGERPRINT = "431785f422150cb685b63062121bc0b8696026c78811ba549bfbea8ddb346fc1"


def write_positions(path, data: dict):
    """VideoPose3D's layout: one member ``positions_3d``, the pickled dict in a 0-d object array."""
    path.parent.mkdir(parents=True, exist_ok=True)
    np.savez(path, positions_3d=np.array(data, dtype=object))
    return path


def walk(rng, frames: int, joints: int) -> np.ndarray:
    """(frames, joints, 3) float32 positions in metres, drifting like a walk."""
    return (rng.normal(size=(1, joints, 3)) * 0.3 + np.linspace(0, 2, frames)[:, None, None]).astype(np.float32)


@pytest.fixture
def humaneva_like(tmp_path):
    """A HumanEva-I-shaped file: subjects out of sorted order, an excluded take, a too-short chunk."""
    rng = np.random.default_rng(0)
    data = {
        "Validate/S3": {"Walking 1 chunk4": walk(rng, 90, 15), "Jog 1 chunk0": walk(rng, 80, 15)},
        "Train/S1": {"Walking 1 chunk0": walk(rng, 100, 15), "Box 1 chunk1": walk(rng, 74, 15)},
        "Validate/S1": {"Gestures 1 chunk0": walk(rng, 75, 15), "Box 1 chunk0": walk(rng, 121, 15)},
    }
    return write_positions(tmp_path / "raw" / "data_3d_humaneva15.npz", data), data


def test_humaneva_store_keeps_the_file_order_splits_exclusions_and_75_frames(humaneva_like, tmp_path):
    path, data = humaneva_like
    report = prepare("humaneva", raw=path.parent, out=tmp_path / "store", progress=False)
    store = MotionStore.open(tmp_path / "store")
    assert store.pose_values == "positions" and store.holds_positions and store.skeleton == "humaneva15"
    assert store.fps == 60.0 and store.split_aliases == {"validation": "test"}
    # the file's order (not sorted); Validate/S3's take excluded, the 74-frame chunk dropped, 75 frames kept
    assert [r.name for r in store.records] == [
        "Validate/S3/Jog 1 chunk0",
        "Train/S1/Walking 1 chunk0",
        "Validate/S1/Gestures 1 chunk0",
        "Validate/S1/Box 1 chunk0",
    ]
    assert [r.split for r in store.records] == ["test", "train", "test", "test"]
    assert [(r.subject, r.action) for r in store.records][:2] == [("Validate/S3", "Jog"), ("Train/S1", "Walking")]
    for record in store.records:  # metres, world frame, root not subtracted: the file's numbers
        subject, sequence = record.name.rsplit("/", 1)
        assert_close(np.array(store.poses(record)), data[subject][sequence])
    lines = "\n".join(report.lines())
    assert "dropped 1 sequences shorter than 75 frames" in lines
    assert "left out 1 sequences the protocol excludes: Validate/S3/Walking 1 chunk4" in lines
    assert "is not the known data_3d_humaneva15.npz" in lines  # another hash is read, and said
    assert store.info["source_sha256"] == hashlib.sha256(path.read_bytes()).hexdigest()


def test_the_file_itself_may_be_given_as_raw(humaneva_like, tmp_path):
    path, _ = humaneva_like
    prepare("humaneva", raw=path, out=tmp_path / "store", progress=False)
    assert len(MotionStore.open(tmp_path / "store")) == 4
    with pytest.raises(InputError, match=r"raw: no data_3d_h36m.npz in this folder"):
        prepare("h36m-positions", raw=path.parent, out=tmp_path / "other", progress=False)


def test_h36m_keeps_17_joints_in_order_and_the_protocol_subjects(tmp_path):
    rng = np.random.default_rng(1)
    data = {
        "S11": {"Walking 1": walk(rng, 130, 32)},
        "S1": {"Directions": walk(rng, 140, 32), "TakingPhoto 1": walk(rng, 126, 32)},
        "S2": {"Walking": walk(rng, 200, 32)},  # no split of the protocol
        "S9": {"Sitting 1": walk(rng, 124, 32)},  # shorter than 25 + 100
    }
    path = write_positions(tmp_path / "raw" / "data_3d_h36m.npz", data)
    report = prepare("h36m-positions", raw=tmp_path / "raw", out=tmp_path / "store", progress=False)
    store = MotionStore.open(tmp_path / "store")
    assert store.skeleton == "h36m17" and store.fps == 50.0 and store.num_joints == 17
    assert [(r.name, r.split) for r in store.records] == [
        ("S11/Walking 1", "test"),
        ("S1/Directions", "train"),
        ("S1/TakingPhoto 1", "train"),
    ]
    # protocol: docs/datasets.md#human36m-positions — the 17 joints kept, in this order
    kept = [0, 1, 2, 3, 6, 7, 8, 12, 13, 14, 15, 17, 18, 19, 25, 26, 27]
    assert_close(np.array(store.poses(1)), data["S1"]["Directions"][:, kept])
    lines = "\n".join(report.lines())
    assert "subjects outside the protocol's splits: S2 (1)" in lines and "dropped 1 sequences" in lines
    assert "no hash of this file is known" in lines
    assert read_positions_motions(path, H36M_POSITIONS_FILE)[0].meta["action"] == "Walking"


def test_h36m17_parents_are_the_32_joint_parents_with_removed_joints_skipped_and_the_shoulders_on_the_thorax():
    h36m, h17 = get_skeleton("h36m"), get_skeleton("h36m17")
    assert h17.subset_of == "h36m" and list(h17.subset_joints) == list(H36M_POSITIONS_FILE.kept_joints)
    position = {j: k for k, j in enumerate(h17.subset_joints)}
    derived = []
    for j in h17.subset_joints:
        p = h36m.parents[j]
        while p >= 0 and p not in position:
            p = h36m.parents[p]
        derived.append(position.get(p, -1))
    derived[11] = derived[14] = 8  # protocol: DLow's loader sets the shoulders' parent to the thorax
    assert list(h17.parents) == derived


@pytest.mark.parametrize(
    ("name", "left", "right", "scored"),
    [
        ("humaneva15", [2, 3, 4, 8, 9, 10], [5, 6, 7, 11, 12, 13], 14),
        ("h36m17", [4, 5, 6, 11, 12, 13], [1, 2, 3, 14, 15, 16], 16),
    ],
)
def test_positions_presets_name_their_sides_and_score_every_joint_but_the_root(name, left, right, scored):
    skeleton = get_skeleton(name)
    assert [j for j, side in enumerate(skeleton.sides) if side == 1] == left
    assert [j for j, side in enumerate(skeleton.sides) if side == -1] == right
    assert [skeleton.mirror_joints[j] for j in left] == right
    assert skeleton.position_joints == tuple(range(1, scored + 1))


class RunsCode:
    def __init__(self, marker):
        self.marker = marker

    def __reduce__(self):
        return os.system, (f"touch {self.marker}",)


def test_a_file_whose_pickle_would_run_code_is_refused_and_nothing_runs(tmp_path):
    marker = tmp_path / "ran"
    path = write_positions(tmp_path / "data_3d_humaneva15.npz", {"Train/S1": {"Walking 1 chunk0": RunsCode(marker)}})
    with pytest.raises(InputError, match=r"data_3d_humaneva15.npz: refused to load: the pickle names (posix|os|nt)\."):
        prepare("humaneva", raw=path, out=tmp_path / "store", progress=False)
    assert not marker.exists() and not (tmp_path / "store").exists()


@pytest.mark.parametrize(
    ("content", "problem"),
    [
        ({"Train/S1": {"Walking 1 chunk0": np.zeros((80, 17, 3), np.float32)}}, r"expected a float array \(T, 15, 3\)"),
        ({"Train/S1": {"Walking 1 chunk0": np.zeros((80, 15, 3), np.int32)}}, "got int32"),
        ({"Train/S1": {"Walking 1 chunk0": np.full((80, 15, 3), np.nan, np.float32)}}, "NaN"),
        ({"Train/S1": [1, 2]}, "must map sequence names to arrays"),
        ({}, "must pickle a non-empty dict"),
    ],
)
def test_a_file_of_another_layout_names_the_file_and_the_sequence(tmp_path, content, problem):
    path = write_positions(tmp_path / "x.npz", content)
    with pytest.raises(InputError, match=rf"x.npz.*{problem}"):
        read_positions_3d(path, joints=15)


def test_a_positions_store_is_refused_by_every_reader_of_exp_maps(humaneva_like, tmp_path):
    path, _ = humaneva_like
    prepare("humaneva", raw=path, out=tmp_path / "store", progress=False)
    store = MotionStore.open(tmp_path / "store")
    refused = r"store: holds joint positions in metres \(a `posecast prepare humaneva` store\), not the exp-maps"
    with pytest.raises(InputError, match=refused + " protocol h36m-3d-256 reads"):
        protocol_samples(store, "h36m-3d-256")
    with pytest.raises(InputError, match=refused):
        fit_normalizer(store, rep="expmap")


# --------------------------------------------------------------------------- the staged HumanEva-I file


@pytest.fixture(scope="module")
def humaneva_file(datasets_dir):
    path = datasets_dir / "humaneva15" / HUMANEVA_FILE.file_name
    if not path.is_file():
        pytest.skip(f"HumanEva-I file not found at {path}")
    return path


def test_the_staged_humaneva_file_holds_77_chunks_of_9577_frames(humaneva_file):
    data = read_positions_3d(humaneva_file, joints=15)
    assert list(data) == ["Train/S1", "Train/S2", "Train/S3", "Validate/S1", "Validate/S2", "Validate/S3"]
    assert sum(map(len, data.values())) == 77 and sum(len(x) for s in data.values() for x in s.values()) == 9577
    assert hashlib.sha256(humaneva_file.read_bytes()).hexdigest() in HUMANEVA_FILE.known_sha256


def test_the_staged_humaneva_store_gives_the_protocol_windows_and_fingerprint(humaneva_file, tmp_path):
    report = prepare("humaneva", raw=humaneva_file.parent, out=tmp_path / "store", progress=False)
    assert "sha256 af6c5e7d…ad53046: VideoPose3D's data_3d_humaneva15.npz" in "\n".join(report.lines())
    store = MotionStore.open(tmp_path / "store")
    counts = {}
    for split in ("train", "test"):
        records = store.sequences(split)
        ids, starts = dlow_windows([r.length for r in records], history=15, future=60)
        counts[split] = Counter(records[i].subject for i in ids)
        if split == "test":  # protocol: one line "subject,sequence,start" a window, in window order
            lines = "".join(
                f"{records[i].subject},{records[i].name.removeprefix(records[i].subject + '/')},{s}\n"
                for i, s in zip(ids, starts)
            )
            assert hashlib.sha256(lines.encode()).hexdigest() == HUMANEVA_TEST_FINGERPRINT
    assert counts["test"] == {"Validate/S1": 64, "Validate/S2": 71, "Validate/S3": 53}  # 188
    assert counts["train"] == {"Train/S1": 73, "Train/S2": 73, "Train/S3": 35}  # 181
