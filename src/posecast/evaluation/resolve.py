"""What a protocol's names resolve to: its metric family, table, criterion and window sampler.

A :class:`~posecast.evaluation.protocols.Protocol` is plain data that names entries of other registries;
this module, above the protocol, family and sampler registries, looks them up and checks a new protocol
against them (``register_protocol``: a name no registry holds is refused before the first evaluation).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping

from posecast.evaluation.families import FAMILIES, MetricFamily, Table
from posecast.evaluation.protocols import PROTOCOLS, Protocol, check_choice, get_protocol
from posecast.evaluation.samplers import SAMPLERS, Sampler

__all__ = [
    "family_of",
    "table_of",
    "criterion_of",
    "sampler_of",
    "check_protocol",
    "register_protocol",
    "default_protocol",
]


def family_of(protocol: str | Protocol) -> MetricFamily:
    """The metric family of ``protocol.metric``: what the protocol predicts, how it scores, prints and validates."""
    proto = get_protocol(protocol)
    return FAMILIES[check_choice(proto, "metric", FAMILIES)]


def table_of(protocol: str | Protocol) -> Table:
    """The family's table of ``protocol.layout``."""
    proto = get_protocol(protocol)
    tables = family_of(proto).tables
    return tables[check_choice(proto, "layout", tables)]


def criterion_of(protocol: str | Protocol) -> Callable[[Mapping], float]:
    """The family's validation criterion ``protocol.validation``: per-frame metrics → score, lower is better."""
    proto = get_protocol(protocol)
    criteria = family_of(proto).criteria
    return criteria[check_choice(proto, "validation", criteria)]


def sampler_of(protocol: str | Protocol) -> Sampler:
    """The window sampler of ``protocol.sampler``."""
    proto = get_protocol(protocol)
    return SAMPLERS[check_choice(proto, "sampler", SAMPLERS)]


def check_protocol(protocol: Protocol) -> Protocol:
    """``protocol`` if every name it gives resolves (family, layout, criterion, sampler) and a ``shift`` goes
    with a sampler that steps by it; a ValueError naming the protocol and the field otherwise."""
    table_of(protocol), criterion_of(protocol)  # noqa: B018 — each raises for a name its registry lacks
    if sampler_of(protocol).takes_shift != (protocol.shift > 0):
        raise ValueError(
            f"protocol {protocol.name}: a positive shift goes with a sampler that steps by it "
            f"({', '.join(name for name, s in SAMPLERS.items() if s.takes_shift)}) only"
        )
    return protocol


def register_protocol(protocol: Protocol) -> Protocol:
    """Add ``protocol`` to the registry; a second protocol of the same name, or a metric family, layout,
    validation criterion or sampler that is not registered, is an error."""
    return PROTOCOLS.add(protocol.name, check_protocol(protocol))


def default_protocol(skeleton: str) -> Protocol:
    """The first registered protocol of a preset skeleton that scores rotations (``bvh-spl`` for a store's own)."""
    return next(
        (p for p in PROTOCOLS.values() if p.skeleton == skeleton and family_of(p).representation == "rotmat"),
        PROTOCOLS["bvh-spl"],
    )
