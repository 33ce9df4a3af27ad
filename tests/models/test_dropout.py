"""posecast's Dropout draws torch's masks (models/dropout.py): the same outputs, gradients and generator state."""

from __future__ import annotations

import pytest
import torch

from posecast.models import dropout
from posecast.models.dropout import Dropout

CASES = {  # name: (input, p, training)
    "float32": (torch.randn(16, 66, 40), 0.5, True),
    "float64": (torch.randn(8, 30, dtype=torch.float64), 0.3, True),
    "p 0.1": (torch.randn(4096), 0.1, True),
    "non-contiguous": (torch.randn(40, 66).T, 0.5, True),
    "p 0": (torch.randn(5, 7), 0.0, True),
    "p 1": (torch.randn(5, 7), 1.0, True),
    "eval": (torch.randn(5, 7), 0.5, False),
    "empty": (torch.randn(0, 7), 0.5, True),
}


def _run(layer: torch.nn.Module, x: torch.Tensor, training: bool, seed: int = 7):
    layer.train(training)
    x = x.clone().requires_grad_()
    torch.manual_seed(seed)
    out = layer(x)
    out.backward(torch.ones_like(out))
    return out.detach(), x.grad, torch.rand(4)  # the draw after: the generator left where torch leaves it


@pytest.mark.parametrize("fast", [True, False], ids=["rand-path", "torch-path"])
@pytest.mark.parametrize("case", list(CASES))
def test_same_masks_outputs_gradients_and_generator_as_torch(case, fast, monkeypatch):
    if not fast:
        monkeypatch.setattr(dropout, "same_masks", lambda: False)
    elif not dropout.same_masks():
        pytest.skip("this build's bernoulli_ does not draw torch.rand's uniforms: Dropout is nn.Dropout here")
    x, p, training = CASES[case]
    got, expected = _run(Dropout(p), x, training), _run(torch.nn.Dropout(p), x, training)
    for a, b in zip(got, expected):
        assert a.dtype == b.dtype and torch.equal(a, b), case


def test_the_fast_path_draws_uniforms_where_they_are_torchs_masks(monkeypatch):
    if not dropout.same_masks():
        pytest.skip("this build's bernoulli_ does not draw torch.rand's uniforms")
    calls = []
    monkeypatch.setattr(torch.nn.Dropout, "forward", lambda self, x: calls.append(x) or x)
    x = torch.randn(3, 4)
    out = Dropout(0.5).train()(x)
    assert not calls and set(torch.unique(out / x).tolist()) <= {0.0, 2.0}  # kept elements scaled by 1 / (1 - p)
    Dropout(0.5).train()(x.T)  # not contiguous: torch's own layer
    assert len(calls) == 1


def test_the_check_fails_where_bernoulli_draws_otherwise(monkeypatch):
    """A build whose masks are not float64 uniforms below q (some torch builds draw them from MKL's stream) keeps
    nn.Dropout."""
    monkeypatch.setattr(
        torch.Tensor,
        "bernoulli_",
        lambda self, q, generator=None: self.copy_(torch.rand(self.shape, generator=generator) < q),
    )  # float32 uniforms: other values, other generator state
    assert dropout.same_masks.__wrapped__() is False
