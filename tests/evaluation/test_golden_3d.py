"""The 3D-joint protocols on the real H3.6M and CMU copies, against the rules of
docs/protocols/mpjpe.md written out by hand."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from posecast.evaluation.runner import baseline_forecaster, evaluate_samples
from posecast.evaluation.samples import protocol_samples
from posecast.skeleton import get_skeleton

pytestmark = pytest.mark.data


def _zero_velocity_mpjpe(positions: np.ndarray, starts) -> np.ndarray:
    """Per-frame MPJPE over all joints of repeating frame draw + 49 for the 25 frames after it."""
    return np.mean(
        [np.linalg.norm(positions[i + 50 : i + 75] - positions[i + 49], axis=-1).mean(-1) for i in starts], axis=0
    )


def test_h36m_3d_256_zero_velocity_walking_by_hand(h36m_dir, fk_by_hand):
    rows = {sub: np.load(h36m_dir / "S5" / f"walking_{sub}.npz")["expmap"][::2] for sub in (1, 2)}  # 25 fps
    sequences = {sub: r[:, 3:].reshape(len(r), 32, 3) for sub, r in rows.items()}
    rng = np.random.RandomState(1234567890)
    draws = [(sub, rng.randint(16, len(sequences[sub]) - 150)) for _ in range(128) for sub in (1, 2)]
    positions = {sub: fk_by_hand(sequence, "h36m") for sub, sequence in sequences.items()}  # FK then windows: the same
    expected = np.mean([_zero_velocity_mpjpe(positions[sub], [i]) for sub, i in draws], axis=0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        samples = protocol_samples(h36m_dir, "h36m-3d-256")
    result = evaluate_samples(
        baseline_forecaster("zero-velocity", skeleton=get_skeleton("h36m"), protocol="h36m-3d-256"), samples
    )
    np.testing.assert_allclose(result["actions"]["walking"]["mpjpe"], expected, rtol=1e-5)
    assert len(result["actions"]) == 11 and result["n_samples"] == 11 * 256


def test_cmu_3d_8_zero_velocity_by_hand(datasets_dir, fk_by_hand):
    root = datasets_dir / "cmu_expmap"
    if not (root / "test").is_dir():
        pytest.skip(f"CMU exp-map copy not found at {root}")
    raw = np.load(root / "test" / "walking" / "walking_1.npz")["expmap"][::2]  # protocol: every 2nd frame
    sequence = raw[:, 3:].reshape(len(raw), 38, 3)
    rng = np.random.RandomState(1234567890)
    starts = [rng.randint(0, len(sequence) - 75) for _ in range(8)]
    expected = _zero_velocity_mpjpe(fk_by_hand(sequence, "cmu"), starts)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        samples = protocol_samples(root, "cmu-3d-8")
    result = evaluate_samples(
        baseline_forecaster("zero-velocity", skeleton=get_skeleton("cmu"), protocol="cmu-3d-8"), samples
    )
    np.testing.assert_allclose(result["actions"]["walking"]["mpjpe"], expected, rtol=1e-5)
