"""Window index arrays, hand-checked, and the SRNN draws re-run as docs/protocols/rotation.md#h36m-srnn spells them."""

from __future__ import annotations

import numpy as np
import pytest

from posecast.data.windows import (
    amass_test_windows,
    amass_validation_windows,
    dlow_windows,
    random_windows,
    srnn_windows,
)


def test_amass_test_windows_by_hand():
    # L=179: none; 180: [0]; 300: [0, 120]; 420: [0, 120, 240]; 419: [0, 120]
    ids, starts = amass_test_windows([179, 180, 300, 420, 419])
    np.testing.assert_array_equal(ids, [1, 2, 2, 3, 3, 3, 4, 4])
    np.testing.assert_array_equal(starts, [0, 0, 120, 0, 120, 240, 0, 120])
    ids, starts = amass_test_windows([10, 7], window=4, stride=3)
    np.testing.assert_array_equal(ids, [0, 0, 0, 1, 1])
    np.testing.assert_array_equal(starts, [0, 3, 6, 0, 3])
    assert amass_test_windows([])[0].shape == (0,)


def test_dlow_windows_by_hand_with_the_exclusive_upper_bound():
    # history 15 + future 60 = 75: L=75 none (the window ending on the last frame is not used); 76: [0];
    # 90: [0]; 91: [0, 15]; 74: none; 121: [0, 15, 30, 45]
    ids, starts = dlow_windows([75, 76, 90, 91, 74, 121], history=15, future=60)
    np.testing.assert_array_equal(ids, [1, 2, 3, 3, 5, 5, 5, 5])
    np.testing.assert_array_equal(starts, [0, 0, 0, 15, 0, 15, 30, 45])
    lengths = np.random.default_rng(0).integers(0, 400, size=50)
    ids, starts = dlow_windows(lengths, history=25, future=100)
    expected = [(i, s) for i, n in enumerate(lengths) for s in range(0, n - 125, 25)]  # protocol: DLow's loop
    assert list(zip(ids.tolist(), starts.tolist())) == expected and ids.dtype == starts.dtype == np.int64
    assert dlow_windows([], history=15, future=60)[0].shape == (0,)
    with pytest.raises(ValueError, match="history must be positive"):
        dlow_windows([100], history=0, future=60)


def test_amass_validation_windows_by_hand():
    ids, starts = amass_validation_windows([144, 145, 1000, 100, 300])
    np.testing.assert_array_equal(ids, [0, 1, 2, 4])  # 100 frames cannot hold a window
    np.testing.assert_array_equal(starts, [0, 0, 428, 78])  # max(L//2 − 72, 0)
    assert (starts + 144 <= np.array([144, 145, 1000, 300])).all()


def test_random_windows_valid_and_uniform():
    lengths = np.array([10, 5, 3, 40])
    ids, starts = random_windows(lengths, 5, 40000, np.random.default_rng(0))
    assert ids.dtype == np.int64 and ids.shape == starts.shape == (40000,)
    assert (starts >= 0).all() and (starts + 5 <= lengths[ids]).all()
    assert 2 not in ids  # too short
    # valid starts: 6, 1, 0, 36 → 43 equally likely (sequence, start) pairs
    counts = np.bincount(ids, minlength=4) / 40000
    np.testing.assert_allclose(counts, [6 / 43, 1 / 43, 0, 36 / 43], atol=0.01)
    seq3 = np.bincount(starts[ids == 3], minlength=36) / (ids == 3).sum()
    np.testing.assert_allclose(seq3, 1 / 36, atol=0.01)
    again = random_windows(lengths, 5, 40000, np.random.default_rng(0))
    np.testing.assert_array_equal(again[1], starts)
    with pytest.raises(ValueError, match="no sequence holds a window of 50"):
        random_windows(lengths, 50, 3, np.random.default_rng(0))


def _srnn_by_spec(T1, T2, rounds):
    rng = np.random.RandomState(1234567890)
    out = []
    for _ in range(rounds):
        out.append((1, rng.randint(16, T1 - 150)))
        out.append((2, rng.randint(16, T2 - 150)))
    return out


@pytest.mark.parametrize("rounds", [4, 128])
def test_srnn_windows_match_spec(rounds):
    sub, starts = srnn_windows(1500, 1261, rounds=rounds)
    assert len(sub) == len(starts) == 2 * rounds
    assert list(zip(sub.tolist(), starts.tolist())) == _srnn_by_spec(1500, 1261, rounds)


def test_srnn_256_continues_the_8():
    sub8, starts8 = srnn_windows(900, 800)
    sub256, starts256 = srnn_windows(900, 800, rounds=128)
    np.testing.assert_array_equal(starts256[:8], starts8)
    assert (starts256 >= 16).all() and (starts256[sub256 == 1] < 750).all() and (starts256[sub256 == 2] < 650).all()


@pytest.mark.data
def test_srnn_on_s5_walking_lengths(h36m_dir):
    """S5 walking at 25 fps is 1500 and 1261 frames; every window x25[s : s+75] fits."""
    from posecast.data.formats import read_h36m

    t1 = read_h36m(h36m_dir / "S5" / "walking_1.npz").num_frames
    t2 = read_h36m(h36m_dir / "S5" / "walking_2.npz").num_frames
    assert (t1, t2) == (1500, 1261)
    sub, starts = srnn_windows(t1, t2)
    assert (starts + 75 <= np.where(sub == 1, t1, t2)).all()


@pytest.mark.data
def test_srnn_zero_velocity_walking_reproduces_spec(h36m_dir):
    """Reader, x[::2], SRNN draws and the x25[s : s+75] window give Martinez's published
    0.39 0.68 0.99 1.15."""
    import torch

    from posecast.data.formats import read_h36m_rows
    from posecast.data.rows import rows_to_expmap_joints
    from posecast.rotations import expmap_to_rotmat, rotmat_to_euler_martinez
    from posecast.skeleton import get_skeleton

    rows = {s: read_h36m_rows(h36m_dir / "S5" / f"walking_{s}.npz") for s in (1, 2)}
    sub, starts = srnn_windows(len(rows[1]), len(rows[2]))
    windows = np.stack([rows[s][t : t + 75] for s, t in zip(sub, starts)])  # (8, 75, 99)
    target = rows_to_expmap_joints(windows[:, 50:], skeleton=get_skeleton("h36m")).copy()  # (8, 25, 32, 3)
    pred = np.repeat(rows_to_expmap_joints(windows[:, 49:50], skeleton=get_skeleton("h36m")), 25, axis=1).copy()
    pred[:, :, [j for j in range(32) if j not in get_skeleton("h36m").major_joints]] = 0

    def euler(x):
        e = rotmat_to_euler_martinez(expmap_to_rotmat(torch.from_numpy(x).double())).reshape(8, 25, 96).numpy()
        e[..., :3] = 0  # root rotation ignored
        return e

    eg, ep = euler(target), euler(pred)
    keep = eg.std(axis=1, keepdims=True) > 1e-4  # per sample, over its target frames
    per_frame = np.sqrt((((eg - ep) * keep) ** 2).sum(-1)).mean(0)
    np.testing.assert_allclose(per_frame[[1, 3, 7, 9]], [0.39, 0.68, 0.99, 1.15], atol=0.005)


def test_srnn_windows_refuse_too_short_sequences():
    from posecast.data.windows import srnn_windows
    from posecast.errors import InputError

    with pytest.raises(InputError, match="subaction 2 has 166 frames"):
        srnn_windows(400, 166)
