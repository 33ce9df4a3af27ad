"""One registry type serves every registry: a duplicate is refused, an unknown name is one line with the
known names and the closest ones."""

import pytest

from posecast.data.datasets import _builtin as datasets
from posecast.errors import InputError
from posecast.evaluation.families import FAMILIES
from posecast.evaluation.protocols import PROTOCOLS
from posecast.models.heads.registry import _HEADS
from posecast.models.registry import _MODELS
from posecast.registry import Registry

REGISTRIES = {"protocol": PROTOCOLS, "metric family": FAMILIES, "dataset": datasets(), "model": _MODELS, "head": _HEADS}


@pytest.mark.parametrize("kind", REGISTRIES)
def test_every_registry_refuses_a_duplicate_and_names_an_unknown(kind):
    registry = REGISTRIES[kind]
    assert isinstance(registry, Registry) and registry.kind == kind
    name = sorted(registry)[0]
    with pytest.raises(ValueError, match="already registered"):
        registry.add(name, registry[name])
    typo = name[:-1] + ("x" if name[-1] != "x" else "y")
    with pytest.raises(InputError, match=rf"unknown {kind} {typo!r} \(did you mean '[^']+'\?\); expected one of "):
        registry[typo]
    with pytest.raises(InputError, match=f"expected one of {', '.join(sorted(registry))}$"):
        registry["zzzzzzzz"]
