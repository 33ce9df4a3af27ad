import math

import pytest

from posecast.training.schedules import learning_rate, per_epoch, staircase


def test_staircase_holds_then_steps():
    values = [staircase(s, base=1e-3, rate=0.98, every=1000) for s in (0, 999, 1000, 1999, 2000, 10_500)]
    expected = [1e-3, 1e-3, 1e-3 * 0.98, 1e-3 * 0.98, 1e-3 * 0.98**2, 1e-3 * 0.98**10]
    assert values == pytest.approx(expected, rel=1e-12)


def test_per_epoch_decay():
    assert per_epoch(0, base=1e-3, rate=0.96) == 1e-3
    assert per_epoch(3, base=1e-3, rate=0.96) == pytest.approx(1e-3 * 0.96**3)


@pytest.mark.parametrize("mode, expected", [("staircase", 1e-3 * 0.95**2), ("epoch", 1e-3 * 0.95**7), ("none", 1e-3)])
def test_learning_rate_modes(mode, expected):
    assert math.isclose(learning_rate(2500, 7, base=1e-3, mode=mode, rate=0.95, every=1000), expected)


def test_unknown_mode_raises():
    with pytest.raises(ValueError, match="cosine"):
        learning_rate(0, 0, base=1e-3, mode="cosine", rate=0.9, every=10)
