"""Window samplers: how a protocol cuts the windows of a split — one :class:`Sampler` entry each.

``Protocol.sampler`` names an entry; ``resolve.sampler_of(protocol)`` returns it. The entry carries
everything that differs between samplers: the function that cuts the windows, the longest target it
allows, whether it needs a prepared store (or also reads a raw folder), how many windows complete data
give, whether it steps by the protocol's ``shift`` and what the store's poses must be. The built-in samplers
(SPL's AMASS windows, Martinez's SRNN draws, Li et al.'s CMU draws, a window every ``shift`` frames, DLow's
windows of joint positions) are registered beside their window functions in
:mod:`posecast.evaluation.samples`; a new sampler is one :func:`register_sampler` call
(``tests/evaluation/test_samplers.py`` adds one and runs a protocol with it). This module is a leaf of types.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

from posecast.registry import Registry

if TYPE_CHECKING:
    from posecast.evaluation.protocols import Protocol
    from posecast.evaluation.samples import ProtocolSamples

__all__ = ["Sampler", "SAMPLERS", "register_sampler"]


@dataclass(frozen=True)
class Sampler:
    """One way of cutting a protocol's windows.

    windows(data, protocol, split, target_frames): the :class:`~posecast.evaluation.samples.ProtocolSamples`
        of ``split`` (``"test"``, ``"validation"``) with ``target_frames`` target frames; ``data`` is a
        ``MotionStore``, or a raw folder where ``needs_store`` is false.
    longest_target(protocol): the most target frames a window can have (``--target-frames``' bound).
    needs_store: the windows come from a prepared store only (``posecast prepare`` first).
    expected(protocol): the number of test windows on complete data (every action); None where the store decides.
    takes_shift: the sampler steps by ``Protocol.shift`` (a protocol of it has a positive shift, others none).
    values: what the store's poses must be (``MotionStore.pose_values``): ``"expmap"`` (local exp-maps) or
        ``"positions"`` (joint positions in metres: the stochastic benchmark's stores).
    """

    name: str
    description: str
    windows: Callable[..., ProtocolSamples]
    longest_target: Callable[[Protocol], int]
    needs_store: bool = True
    expected: Callable[[Protocol], int | None] = lambda protocol: None
    takes_shift: bool = False
    values: str = "expmap"


#: the registered samplers; the first read imports the built-in ones (:mod:`posecast.evaluation.samples`)
SAMPLERS: Registry[Sampler] = Registry("window sampler", builtins=("posecast.evaluation.samples",))


def register_sampler(sampler: Sampler) -> Sampler:
    """Add ``sampler`` under ``sampler.name``; a second sampler of the same name is an error."""
    return SAMPLERS.add(sampler.name, sampler)
