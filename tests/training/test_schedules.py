import functools
import math

import pytest

from posecast.training.schedules import learning_rate, linear_after, per_epoch, piecewise, staircase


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


def test_linear_is_dlows_lambda_rule_epoch_by_epoch():
    # DLow (both stages): 1 − max(0, e − 100) / (500 − 100 + 1) at epoch e, counted from 0
    for epoch in (0, 1, 99, 100, 101, 250, 499):
        expected = 1e-3 * (1.0 - max(0, epoch - 100) / 401)
        assert linear_after(epoch, base=1e-3, constant=100, epochs=500) == pytest.approx(expected, rel=1e-12)
    assert linear_after(499, base=1.0, constant=100, epochs=500) == pytest.approx(2 / 401)  # the last epoch
    assert linear_after(10**6, base=1.0, constant=100, epochs=500) == pytest.approx(1 / 401)  # never below zero
    by_steps = [
        learning_rate(s, s // 15, base=1.0, mode="linear", rate=1, every=1, constant_epochs=2, epochs=4)
        for s in range(0, 90, 15)
    ]  # epochs of 15 steps
    assert by_steps == pytest.approx([1.0, 1.0, 1.0, 1 - 1 / 3, 1 - 2 / 3, 1 - 2 / 3])
    with pytest.raises(ValueError, match="constant <= epochs"):
        linear_after(0, base=1.0, constant=5, epochs=4)
