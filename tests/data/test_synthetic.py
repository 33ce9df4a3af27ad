"""Synthetic SMPL motion: determinism, shapes, the store, and structure a predictor can learn."""

from __future__ import annotations

import numpy as np
import pytest

from posecast.data.synthetic import SYNTHETIC_KINDS, generate, generate_one, write_synthetic_store
from posecast.data.windows import amass_test_windows


def test_deterministic_and_independent_of_set_size():
    a = generate(6, seed=3, length=120)
    b = generate(6, seed=3, length=120)
    for x, y in zip(a, b):
        np.testing.assert_array_equal(x.expmap, y.expmap)
    np.testing.assert_array_equal(generate(2, seed=3, length=120)[1].expmap, a[1].expmap)
    assert not np.array_equal(generate(1, seed=4, length=120)[0].expmap, a[0].expmap)
    m = a[0]
    assert m.expmap.shape == (120, 24, 3) and m.expmap.dtype == np.float32 and m.fps == 60.0 and m.skeleton == "smpl"
    assert not m.expmap[:, 22:].any() and not m.expmap[:, 0].any()  # hands and root stay identity
    assert np.isfinite(m.expmap).all() and np.linalg.norm(m.expmap, axis=-1).max() < np.pi


def test_every_kind_moves_and_is_periodic():
    for kind in SYNTHETIC_KINDS:
        x = generate_one(0, seed=0, length=600, kind=kind).expmap
        assert x[:, 1:22].std(axis=0).max() > 0.02, kind
        # left hip flexion: strong autocorrelation at some lag of one stride (0.5–2.5 s at 60 fps)
        s = x[:, 1, 0] - x[:, 1, 0].mean()
        ac = np.array([np.dot(s[:-k], s[k:]) / np.dot(s, s) for k in range(30, 150)])
        assert ac.max() > 0.5, kind


def test_store_splits(tmp_path):
    store = write_synthetic_store(tmp_path / "syn", 20, seed=0, length=200)
    assert store.dataset == "synthetic" and store.fps == 60.0 and store.skeleton == "smpl"
    assert [len(store.sequences(s)) for s in ("train", "validation", "test")] == [16, 2, 2]
    ids, starts = amass_test_windows(store.lengths)
    assert store.gather(ids, starts, 180).shape == (20, 180, 24, 3)


def _lagged(x: np.ndarray, p: int) -> np.ndarray:
    """(T, C) → (T − p, p·C + 1): the p previous frames, newest first, and a bias."""
    return np.concatenate([x[p - 1 - k : len(x) - 1 - k] for k in range(p)] + [np.ones((len(x) - p, 1))], axis=1)


def test_linear_predictor_beats_zero_velocity():
    """Learnable structure: a least-squares AR(5) map fitted on 12 sequences, rolled out 0.5 s on 8 others,
    beats zero-velocity.
    """
    p, seed_end, horizon = 5, 200, 30
    body = [m.expmap[:, 1:22].reshape(-1, 63).astype(np.float64) for m in generate(12, seed=1, length=400)]
    weights, *_ = np.linalg.lstsq(
        np.concatenate([_lagged(x, p) for x in body]), np.concatenate([x[p:] for x in body]), rcond=1e-6
    )
    err_model, err_zero = [], []
    for i in range(50, 58):
        x = generate_one(i, seed=1, length=400).expmap[:, 1:22].reshape(-1, 63).astype(np.float64)
        history = list(x[seed_end - p : seed_end])
        for _ in range(horizon):  # autoregressive rollout
            history.append(np.concatenate([history[-1 - k] for k in range(p)] + [[1.0]]) @ weights)
        target = x[seed_end : seed_end + horizon]
        err_model.append(np.abs(np.array(history[p:]) - target).mean())
        err_zero.append(np.abs(x[seed_end - 1] - target).mean())
    assert np.mean(err_model) < 0.6 * np.mean(err_zero)


def _euler_singularity_share(expmap: np.ndarray) -> float:
    """Largest share, over the major joints, of frames whose Martinez middle angle is within ~18° of ±π/2."""
    import torch

    from posecast.rotations import expmap_to_rotmat
    from posecast.skeleton import get_skeleton

    major = list(get_skeleton("smpl").major_joints)
    r02 = expmap_to_rotmat(torch.from_numpy(expmap[:, major]).double())[..., 0, 2].abs()  # sin of the middle angle
    return float((r02 > 0.95).double().mean(0).max())


def _noisy_euler_to_joint_angle(expmap: np.ndarray) -> float:
    """Euler / joint-angle sum until 1000 ms for the poses perturbed by 0.05 rad (a good model's errors)."""
    import torch

    from posecast.evaluation import score
    from posecast.rotations import expmap_to_rotmat
    from posecast.skeleton import get_skeleton

    major = list(get_skeleton("smpl").major_joints)
    frames = len(expmap) // 60 * 60
    target = expmap_to_rotmat(torch.from_numpy(expmap[:frames, major]).double()).reshape(-1, 60, len(major), 3, 3)
    gen = torch.Generator().manual_seed(0)
    pred = target @ expmap_to_rotmat(0.05 * torch.randn(*target.shape[:-2], 3, generator=gen, dtype=torch.float64))
    until = score(pred.flatten(-3).numpy(), target.flatten(-3).numpy(), protocol="amass-spl", skeleton="smpl")["until"][
        "60"
    ]
    return until["euler"] / until["joint_angle"]


def _synthetic_frames() -> np.ndarray:
    return np.concatenate([m.expmap for m in generate(24, seed=0, length=600, kinds=SYNTHETIC_KINDS)])


def test_no_joint_is_parked_at_the_euler_singularity():
    """No joint of the synthetic motion sits near the middle angle ≈ π/2, where Martinez's Euler error wraps
    (the running elbows once did), so Euler and joint-angle errors agree as on real data."""
    frames = _synthetic_frames()
    assert _euler_singularity_share(frames) < 0.05  # ACCAD: 0.039 (the next test)
    # Euler and joint angle then tell the same story: ACCAD gives 2.6 for the same perturbation
    assert 1.5 < _noisy_euler_to_joint_angle(frames) < 4.0


@pytest.mark.data
def test_euler_to_joint_angle_ratio_is_that_of_real_accad_motion(datasets_dir):
    from posecast.data.formats.amass import read_amass

    files = sorted((datasets_dir / "amass_accad_body66").rglob("*.npz"))[::4]
    if not files:
        pytest.skip("no ACCAD .npz files")
    real = np.concatenate([read_amass(f).expmap for f in files])
    synthetic = _synthetic_frames()
    assert _euler_singularity_share(synthetic) <= max(_euler_singularity_share(real), 0.01)
    ratio_real, ratio_synthetic = _noisy_euler_to_joint_angle(real), _noisy_euler_to_joint_angle(synthetic)
    assert abs(np.log(ratio_synthetic / ratio_real)) < np.log(1.5), (ratio_synthetic, ratio_real)
