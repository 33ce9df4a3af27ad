"""The shared unrolling: runs of ground-truth inputs go through the cell at once, with the same result."""

from __future__ import annotations

import pytest
import torch

from posecast.models.base import unroll


def toy_step(inputs: torch.Tensor, state):
    """A recurrent toy: the state accumulates the inputs; the prediction is input + 0.5·state."""
    state = torch.zeros_like(inputs[:, 0]) if state is None else state
    preds = []
    for t in range(inputs.shape[1]):
        state = 0.9 * state + inputs[:, t]
        preds.append(inputs[:, t] + 0.5 * state)
    pred = torch.stack(preds, dim=1)
    return pred, pred - inputs, state


@pytest.mark.parametrize(
    "teacher", [[True] * 5, [False] * 5, [True, False, True, True, False], [False, True, True, False, True]]
)
def test_unroll_equals_one_step_at_a_time(teacher):
    torch.manual_seed(0)
    first, targets = torch.randn(2, 1, 3), torch.randn(2, 5, 3)
    pred, raw = unroll(toy_step, first, None, num_frames=5, targets=targets, teacher=teacher)
    expected, inputs, state = [], first, None
    for t in range(5):
        if t > 0:
            inputs = targets[:, t - 1 : t] if teacher[t] else expected[-1]
        out, _, state = toy_step(inputs, state)
        expected.append(out)
    torch.testing.assert_close(pred, torch.cat(expected, dim=1))
    assert raw.shape == pred.shape


def test_unroll_calls_the_cell_once_under_full_teacher_forcing():
    calls = []

    def counting(inputs, state):
        calls.append(inputs.shape[1])
        return toy_step(inputs, state)

    unroll(counting, torch.zeros(1, 1, 2), None, num_frames=4, targets=torch.ones(1, 4, 2), teacher=[True] * 4)
    assert calls == [4]
