import functools
import math

import pytest

from posecast.training.schedules import learning_rate, per_epoch, piecewise, staircase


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


def test_piecewise_is_iteration_based():
    # siMLPe's recipe (docs/models/simlpe.md#presets): 3e-4 for the first 30,000 steps (0 … 29,999), then 1e-5
    lr = functools.partial(piecewise, base=3e-4, milestones=[30000], values=[1e-5])
    assert [lr(s) for s in (0, 29_999, 30_000, 39_999)] == [3e-4, 3e-4, 1e-5, 1e-5]
    three = functools.partial(piecewise, base=1.0, milestones=[2, 5], values=[0.5, 0.25])
    assert [three(s) for s in range(7)] == [1.0, 1.0, 0.5, 0.5, 0.5, 0.25, 0.25]
    assert learning_rate(3, 0, base=1.0, mode="piecewise", rate=0.9, every=1, milestones=[2], values=[0.1]) == 0.1
    with pytest.raises(ValueError, match="one value per milestone"):
        piecewise(0, base=1.0, milestones=[1, 2], values=[0.1])
