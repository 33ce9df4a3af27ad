"""Joint positions in metres (a positions store's) as the network's xyz features: the root subtracted and
dropped, joint-major, written out by hand; the normalizer fit and the training batches take the same path."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from torch.testing import assert_close

from posecast.data.features import pose_features, positions_to_features, to_features
from posecast.data.normalization import fit_normalizer
from posecast.data.prepare import prepare
from posecast.data.store import MotionStore
from posecast.skeleton import get_skeleton
from posecast.training.batches import TrainBatches
from posecast.training.sampler import WindowSampler


def _positions(frames: int, joints: int, *, seed: int = 0) -> torch.Tensor:
    g = torch.Generator().manual_seed(seed)
    return torch.randn(2, frames, joints, 3, generator=g) + torch.tensor([3.0, -1.0, 0.9])  # far from the origin


@pytest.mark.parametrize("name", ["humaneva15", "h36m17"])
def test_positions_become_root_relative_root_dropped_joint_major(name):
    skeleton = get_skeleton(name)
    positions = _positions(4, skeleton.num_joints)
    expected = torch.empty(2, 4, 3 * (skeleton.num_joints - 1))
    for b in range(2):
        for t in range(4):
            for k, j in enumerate(range(1, skeleton.num_joints)):  # every joint but the root, in order
                expected[b, t, 3 * k : 3 * k + 3] = positions[b, t, j] - positions[b, t, 0]
    assert_close(positions_to_features(positions, skeleton), expected)
    assert_close(pose_features(positions, name, "xyz", values="positions"), expected)


def test_pose_features_of_exp_maps_are_to_features_and_positions_give_xyz_only():
    expmap = torch.rand(1, 3, 24, 3, dtype=torch.float64)
    assert_close(pose_features(expmap, "smpl", "rotmat"), to_features(expmap, "smpl", "rotmat"))
    with pytest.raises(ValueError, match="xyz features only"):
        pose_features(_positions(3, 15), "humaneva15", "rotmat", values="positions")
    with pytest.raises(ValueError, match=r"\(\.\.\., T, 15, 3\)"):
        positions_to_features(torch.zeros(1, 3, 14, 3), "humaneva15")


@pytest.fixture
def positions_store(tmp_path):
    """A HumanEva-I-layout file with a train chunk of each subject, prepared into a positions store."""
    rng = np.random.default_rng(3)
    chunk = lambda frames: (rng.normal(size=(frames, 15, 3)) + [1.0, 2.0, 0.9]).astype(np.float32)  # noqa: E731
    data = {f"Train/S{k}": {"Walking 1 chunk0": chunk(90 + 5 * k)} for k in (1, 2, 3)}
    data["Validate/S1"] = {"Jog 1 chunk0": chunk(80)}
    raw = tmp_path / "data_3d_humaneva15.npz"
    np.savez(raw, positions_3d=np.array(data, dtype=object))
    prepare("humaneva", raw=raw, out=tmp_path / "store", progress=False)
    return MotionStore.open(tmp_path / "store")


def test_the_normalizer_and_the_batches_read_positions_stores_as_xyz(positions_store):
    store, skeleton = positions_store, get_skeleton("humaneva15")
    records = store.sequences("train")
    frames = np.concatenate([np.asarray(store.poses(r)) for r in records])  # (F, 15, 3)
    features = (frames[:, 1:] - frames[:, :1]).reshape(len(frames), -1)  # written out: (F, 42)
    normalizer = fit_normalizer(store, rep="xyz", mode="std")
    assert_close(normalizer.mean, features.astype(np.float64).mean(0), rtol=1e-6, atol=1e-6)
    identity = fit_normalizer(store, rep="xyz", mode="none")
    for cache in (True, False):
        sampler = WindowSampler([r.length for r in records], window=20, batch_size=4, seed=1, mode="independent")
        batches = TrainBatches(
            store,
            record_ids=[r.id for r in records],
            sampler=sampler,
            skeleton=skeleton,
            rep="xyz",
            normalizer=identity,
            seed_frames=5,
            target_frames=15,
            cache=cache,
        )
        drawn = WindowSampler([r.length for r in records], window=20, batch_size=4, seed=1, mode="independent")
        seq, starts = drawn.next_batch()
        seed, target = batches.next_batch()
        poses = store.gather([records[i].id for i in seq], starts, 20)  # (4, 20, 15, 3)
        expected = torch.from_numpy((poses[:, :, 1:] - poses[:, :, :1]).reshape(4, 20, 42))
        assert_close(torch.cat([seed, target], dim=1), expected, msg=f"cache={cache}")
