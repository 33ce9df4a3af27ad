"""HumanEva-I windows of the stochastic benchmark from the staged VideoPose3D file (skipped where absent), as the
``humaneva-dlow`` protocol cuts them: its ``dlow`` sampler, the one home of those windows, on a store prepared from
the file (``tests/conftest.py``'s ``humaneva_store``). The metric tests check the kernel on them against the
published numbers; ``tests/evaluation/test_stochastic_protocols.py`` checks the windows themselves.
"""

from __future__ import annotations

from types import SimpleNamespace

import pytest

from posecast.data.windows import window_list_sha256
from posecast.evaluation.samples import protocol_samples
from posecast.evaluation.stochastic_scoring import scored_windows


def protocol_windows(store, split: str) -> SimpleNamespace:
    """``keys`` (subject, sequence, start), ``seed`` (N, 15, 42) and ``future`` (N, 60, 42) float32 root-relative
    metres, ``fingerprint`` (the sha256 of the window list) of humaneva-dlow's windows of ``split``."""
    windows = scored_windows(protocol_samples(store, "humaneva-dlow", split=split))
    keys = list(zip(windows.subjects.tolist(), windows.sequences.tolist(), windows.starts.tolist()))
    fingerprint = window_list_sha256(windows.subjects, windows.sequences, windows.starts)
    return SimpleNamespace(keys=keys, seed=windows.seed.numpy(), future=windows.target.numpy(), fingerprint=fingerprint)


@pytest.fixture(scope="session")
def humaneva_test(humaneva_store) -> SimpleNamespace:
    """The 188 test windows."""
    return protocol_windows(humaneva_store, "test")


@pytest.fixture(scope="session")
def humaneva_train(humaneva_store) -> SimpleNamespace:
    """DLow's windows of the training split (181): the protocol's validation windows."""
    return protocol_windows(humaneva_store, "validation")
