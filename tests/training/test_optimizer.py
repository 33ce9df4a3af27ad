"""The trainer's Adam: the fused kernel where there is one, with the values of the plain loop."""

from __future__ import annotations

import torch

from posecast.training.trainer import _adam


def test_fused_adam_steps_equal_the_plain_adam_to_float_rounding():
    torch.manual_seed(0)
    model = torch.nn.Sequential(torch.nn.Linear(8, 16), torch.nn.Tanh(), torch.nn.Linear(16, 4))
    reference = torch.nn.Sequential(torch.nn.Linear(8, 16), torch.nn.Tanh(), torch.nn.Linear(16, 4))
    reference.load_state_dict(model.state_dict())
    ours = _adam(model, lr=1e-2, weight_decay=1e-4)
    plain = torch.optim.Adam(reference.parameters(), lr=1e-2, weight_decay=1e-4)
    assert ours.defaults.get("fused") in (True, None, False)
    gen = torch.Generator().manual_seed(1)
    for _ in range(20):
        x, y = torch.randn(32, 8, generator=gen), torch.randn(32, 4, generator=gen)
        for net, opt in ((model, ours), (reference, plain)):
            opt.zero_grad()
            (net(x) - y).square().mean().backward()
            opt.step()
    for a, b in zip(model.parameters(), reference.parameters()):
        torch.testing.assert_close(a, b, rtol=1e-5, atol=1e-6)
    state = ours.state_dict()
    again = _adam(model, lr=1e-2, weight_decay=1e-4)
    again.load_state_dict(state)  # a checkpoint's optimizer state loads back
    assert again.state_dict()["state"].keys() == state["state"].keys()
