"""3DPW: Python-2 pickles read with an unpickler that builds numpy arrays only (docs/datasets.md#3dpw)."""

import os
import pickle

import numpy as np
import pytest
from torch.testing import assert_close

from posecast.data.formats.dpw3d import read_3dpw
from posecast.data.prepare import prepare
from posecast.data.store import MotionStore
from posecast.errors import InputError
from posecast.fileio import load_numpy_pickle


@pytest.fixture
def people():
    rng = np.random.default_rng(0)
    return [rng.normal(scale=0.3, size=(161, 72)), rng.normal(scale=0.3, size=(90, 72))]


def test_a_python2_pickle_reads_every_person_every_2nd_frame_22_joints(tmp_path, people, write_3dpw):
    path = tmp_path / "test" / "seq.pkl"
    write_3dpw(path, people)
    assert pickle.SHORT_BINSTRING in path.read_bytes()  # Python 2 strings, decoded as latin-1
    assert load_numpy_pickle(path)["sequence"] == "downtown_walking_00"
    motions = read_3dpw(path)
    assert [m.num_frames for m in motions] == [81, 45]  # ceil(161 / 2), ceil(90 / 2)
    for motion, poses in zip(motions, people):
        assert motion.skeleton == "smpl_p3d0" and motion.fps == 30.0
        assert_close(motion.expmap, poses[::2].reshape(-1, 24, 3)[:, :22].astype(np.float32))


def test_a_pickle_that_would_run_code_is_refused_without_running(tmp_path):
    marker = tmp_path / "ran"

    class Evil:
        def __reduce__(self):
            return os.system, (f"touch {marker}",)

    path = tmp_path / "test" / "evil.pkl"
    path.parent.mkdir()
    path.write_bytes(pickle.dumps({"poses_60Hz": [Evil()]}, protocol=2))
    with pytest.raises(InputError, match=r"evil\.pkl: refused to load: the pickle names (posix|os|nt)\.system"):
        read_3dpw(path)
    assert not marker.exists()
    with pytest.raises(InputError, match="evil.pkl"):
        prepare("3dpw", raw=tmp_path, out=tmp_path / "store", progress=False)
    assert not marker.exists() and not (tmp_path / "store").exists()


@pytest.mark.parametrize(
    "content, problem",
    [
        (pickle.dumps([1, 2], protocol=2), "expected a dict with 'poses_60Hz'"),
        (pickle.dumps({"poses_60Hz": []}, protocol=2), "non-empty list"),
        (b"not a pickle", "cannot read pickle"),
    ],
)
def test_a_bad_3dpw_file_names_itself(tmp_path, content, problem):
    path = tmp_path / "bad.pkl"
    path.write_bytes(content)
    with pytest.raises(InputError, match=f"bad.pkl: .*{problem}"):
        read_3dpw(path)


def test_prepare_3dpw_keeps_every_person_of_each_split(tmp_path, people, write_3dpw):
    write_3dpw(tmp_path / "raw" / "test" / "a.pkl", people)
    write_3dpw(tmp_path / "raw" / "train" / "b.pkl", people[:1])
    prepare("3dpw", raw=tmp_path / "raw", out=tmp_path / "store", progress=False)
    store = MotionStore.open(tmp_path / "store")
    assert store.skeleton == "smpl_p3d0" and store.fps == 30.0
    assert sorted(r.name for r in store.sequences("test")) == ["test/a/0", "test/a/1"]
    assert [r.length for r in store.sequences("train")] == [81]
    rates = [(r.source_fps, r.stride, r.source_frames) for r in store.sequences("test")]
    assert rates == [(60.0, 2, 161), (60.0, 2, 90)]  # each person's raw 60 Hz length, every 2nd frame kept
