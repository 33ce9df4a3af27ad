"""One registry type serves every registry: a duplicate is refused, an unknown name is one line with the
known names and the closest ones."""

import sys

import pytest

from posecast.data.datasets import DATASETS
from posecast.errors import InputError
from posecast.evaluation.families import FAMILIES
from posecast.evaluation.protocols import PROTOCOLS
from posecast.evaluation.samplers import SAMPLERS
from posecast.models.heads.registry import HEADS
from posecast.models.registry import MODELS
from posecast.registry import Registry

REGISTRIES = {
    registry.kind: registry
    for registry in (PROTOCOLS, FAMILIES, SAMPLERS, DATASETS, MODELS, HEADS)
    + tuple(family.metrics for family in FAMILIES.values())
}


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


def _toy_modules(folder, names):
    """A toy registry module and built-in modules that register one entry each; ``flaky`` registers its entry,
    then fails to import the first time (a missing dependency, say) and imports the second time."""
    (folder / "toy_registry.py").write_text(
        f"from posecast.registry import Registry\nTOYS = Registry('toy', builtins={tuple(names)!r})\n"
    )
    for name in names:
        fail = (
            "import pathlib\n"
            "flag = pathlib.Path(__file__).with_suffix('.failed')\n"
            "if not flag.exists():\n"
            "    flag.write_text('')\n"
            "    raise ImportError('a dependency is missing (once)')\n"
        )
        body = f"from toy_registry import TOYS\nTOYS.add({name!r}, {name!r})\n" + (fail if "flaky" in name else "")
        (folder / f"{name}.py").write_text(body)


@pytest.fixture
def toys(tmp_path, monkeypatch):
    names = ("toy_first", "toy_flaky", "toy_last")
    _toy_modules(tmp_path, names)
    monkeypatch.syspath_prepend(str(tmp_path))
    for module in ("toy_registry", *names):
        monkeypatch.delitem(sys.modules, module, raising=False)  # removed again after the test
    import toy_registry

    yield toy_registry.TOYS
    for module in ("toy_registry", *names):
        sys.modules.pop(module, None)


def test_importing_a_registry_loads_nothing_and_its_first_read_loads_its_built_ins(tmp_path, monkeypatch):
    _toy_modules(tmp_path, ("toy_one", "toy_two"))
    monkeypatch.syspath_prepend(str(tmp_path))
    for module in ("toy_registry", "toy_one", "toy_two"):
        monkeypatch.delitem(sys.modules, module, raising=False)
    import toy_registry

    try:
        assert not toy_registry.TOYS.is_loaded and "toy_one" not in sys.modules
        assert list(toy_registry.TOYS) == ["toy_one", "toy_two"] and toy_registry.TOYS.is_loaded
    finally:
        for module in ("toy_registry", "toy_one", "toy_two"):
            sys.modules.pop(module, None)


def test_a_built_in_module_that_fails_to_import_leaves_the_registry_unloaded_and_the_next_read_completes_it(toys):
    with pytest.raises(ImportError, match="missing"):
        toys["toy_first"]
    assert not toys.is_loaded  # not marked loaded: the next read tries again, no registry half full for good
    assert list(toys) == ["toy_first", "toy_flaky", "toy_last"] and toys.is_loaded
    assert toys["toy_flaky"] == "toy_flaky"  # registered by the failed import, then again by the good one
    with pytest.raises(ValueError, match="already registered"):
        toys.add("toy_flaky", "again")  # once loaded, a second entry of a name is refused again
