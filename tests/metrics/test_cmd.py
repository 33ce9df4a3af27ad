"""CMD (BeLFusion's definition): motion curves and the weighted per-class distance against written-out loops,
BeLFusion's Human3.6M constants and class names, and posecast's own HumanEva-I constants from the file."""

import math

import numpy as np
import pytest
import torch
from torch.testing import assert_close

from posecast.errors import InputError
from posecast.metrics.cmd import (
    H36M_ACTIONS,
    H36M_CMD_CONSTANTS,
    HUMANEVA_ACTIONS,
    HUMANEVA_CMD_CONSTANTS,
    action_class,
    action_classes,
    cmd,
    cmd_constants,
    motion_curves,
)
from posecast.metrics.multimodal import multimodal_sets
from posecast.metrics.stochastic import StochasticScorer


def test_motion_curve_is_the_mean_over_samples_and_joints_of_each_joints_step():
    rng = np.random.default_rng(0)
    pred = rng.normal(size=(3, 4, 5, 6))  # (n, K, T, 2 joints · 3)
    want = np.zeros((3, 4))
    for i in range(3):
        for t in range(1, 5):
            steps = [
                math.dist(pred[i, k, t, 3 * j : 3 * j + 3], pred[i, k, t - 1, 3 * j : 3 * j + 3])
                for k in range(4)
                for j in range(2)
            ]
            want[i, t - 1] = sum(steps) / len(steps)
    assert_close(motion_curves(torch.as_tensor(pred)), torch.as_tensor(want))


def test_cmd_hand_computed():
    # T − 1 = 3 frames; class 0 has windows 0 and 2, class 1 window 1, class 2 none (it does not count)
    curves = torch.tensor([[1.0, 2.0, 3.0], [0.5, 0.5, 0.5], [3.0, 2.0, 1.0]])
    classes = torch.tensor([0, 1, 0])
    constants = (1.0, 0.0, 9.0)
    # class 0: M = [2, 2, 2], |M − 1| = 1 each, weights 3, 2, 1 → 6; class 1: |0.5| · (3 + 2 + 1) = 3
    assert cmd(curves, classes, constants=constants) == pytest.approx(2 / 3 * 6 + 1 / 3 * 3)


def test_cmd_equals_belfusions_loop_on_random_curves():
    rng = np.random.default_rng(1)
    curves, classes = rng.uniform(0, 0.01, (40, 99)), rng.integers(0, 15, 40)
    total = 0.0
    for c, ref in enumerate(H36M_CMD_CONSTANTS):  # BeLFusion: Σ_c cmd(mean curve of c, μ_c) · n_c / N
        mask = classes == c
        if mask.any():
            mean = curves[mask].mean(0)
            big_t = len(mean) + 1
            total += sum((big_t - t) * abs(mean[t - 1] - ref) for t in range(1, big_t)) * mask.sum() / len(classes)
    assert cmd(curves, classes) == pytest.approx(total, rel=1e-12)


def test_the_scorer_keeps_the_motion_curves_of_its_chunks():
    rng = np.random.default_rng(2)
    futures, pred = rng.normal(size=(5, 6, 9)), rng.normal(size=(5, 3, 6, 9))
    scorer = StochasticScorer(futures, multimodal_sets(rng.normal(size=(5, 9))), motion=True, budget=1)
    scorer.add([3, 4], pred[3:])
    scorer.add([0, 1, 2], pred[:3])
    assert_close(scorer.motion_curves(), motion_curves(torch.as_tensor(pred)))


def test_belfusions_h36m_classes_and_constants():
    assert len(H36M_ACTIONS) == len(H36M_CMD_CONSTANTS) == 15
    assert (H36M_ACTIONS[10], H36M_CMD_CONSTANTS[10]) == ("Photo", 0.004347639393585013)
    assert (H36M_ACTIONS[12], H36M_CMD_CONSTANTS[12]) == ("Walking", 0.007537553520400006)
    # suffixes after the first space are dropped ("Walking 1", "Box 1 chunk2")
    assert [action_class(name) for name in ("Walking 1", "WalkDog", "WalkTogether 1", "SittingDown 1")] == [
        12,
        13,
        14,
        8,
    ]
    assert action_classes(["Box 1 chunk2", "Jog 1 chunk0"], HUMANEVA_ACTIONS).tolist() == [4, 1]
    with pytest.raises(InputError, match="'Waling' is no CMD class .*did you mean 'Walking'"):
        action_class("Waling 1")


def test_cmd_constants_are_per_class_means_of_the_futures_motion():
    rng = np.random.default_rng(3)
    futures, classes = rng.normal(size=(6, 4, 6)), np.array([0, 1, 0, 0, 1, 1])
    per_window = motion_curves(torch.as_tensor(futures)[:, None]).mean(-1)
    want = torch.stack([per_window[classes == c].mean() for c in (0, 1)] + [torch.tensor(float("nan"))])
    assert_close(cmd_constants(futures, classes, num_classes=3), want.double(), equal_nan=True)


def test_posecasts_humaneva_constants_come_from_the_training_windows(humaneva_train):
    assert humaneva_train.future.shape == (181, 60, 42)
    names = [name for _, name, _ in humaneva_train.keys]
    got = cmd_constants(
        humaneva_train.future, action_classes(names, HUMANEVA_ACTIONS), num_classes=len(HUMANEVA_ACTIONS)
    )
    assert_close(got, torch.tensor(HUMANEVA_CMD_CONSTANTS, dtype=torch.float64), rtol=1e-9, atol=0)
