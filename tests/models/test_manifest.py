"""models.manifest: the built-in models read from the catalog and their ``@register_model`` lines without torch
equal the registry, and the catalog leaves no registering file out."""

from __future__ import annotations

import subprocess
import sys

import pytest

from posecast.models import list_heads, model_entry
from posecast.models.heads import head_entry
from posecast.models.manifest import (
    _HERE,
    _registrations,
    builtin_models,
    head_modules,
    known_baselines,
    known_importers,
    model_modules,
)

BUILT_IN = sorted(builtin_models())


def test_every_registered_built_in_model_is_in_the_manifest():
    from posecast.models import list_models

    registered = {name for name in list_models() if model_entry(name).cls.__module__ in model_modules()}
    assert registered == set(BUILT_IN)


@pytest.mark.parametrize("name", BUILT_IN)
def test_the_static_view_of_a_model_equals_its_registration(name):
    info, entry = builtin_models()[name], model_entry(name)
    assert (info.module, info.baseline, info.baseline_name) == (
        entry.cls.__module__,
        entry.baseline,
        entry.baseline_name,
    )
    assert info.representations == entry.representations  # every built-in states them literally (or not at all)
    assert info.import_preset == (entry.importer and entry.importer.preset)


def test_the_importers_are_known_without_torch_and_equal_the_entries():
    from posecast.models import list_models

    assert known_importers() == {n: model_entry(n).importer.preset for n in list_models() if model_entry(n).importer}
    assert set(known_importers()) >= {"simlpe", "ltd", "hisrep"}


def test_the_catalog_imports_every_file_that_registers_a_model_or_a_head():
    def module(path):
        return "posecast." + ".".join(path.relative_to(_HERE.parent).with_suffix("").parts)

    files = {module(path): path for path in sorted(_HERE.rglob("*.py"))}
    for decorator, listed in (("register_model", model_modules()), ("register_head", head_modules())):
        registering = {m for m, _ in _registrations(files, decorator)}
        assert registering == set(listed), decorator


def test_the_head_modules_are_those_that_register_the_heads():
    assert {head_entry(name).build.__module__ for name in list_heads()} == set(head_modules())


def test_the_baselines_are_known_without_torch():
    code = (
        "import sys\n"
        "from posecast.models.manifest import known_baselines\n"
        "print(' '.join(known_baselines()), 'torch' in sys.modules)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.split()
    assert out == [*known_baselines(), "False"]
    assert {"zero-velocity", "constant-velocity"} <= set(out)


def test_a_decorator_is_read_from_its_literal_arguments(tmp_path):
    (tmp_path / "toys.py").write_text(
        "REPS = ('xyz',)\n"
        "@register_model('plain')\nclass A: ...\n"
        "@registry.register_model('still', baseline=True, representations=('quat', 'rotmat'))\nclass B: ...\n"
        "@register_model('named', representations=REPS)\nclass C: ...\n"
        "@other('ignored')\nclass D: ...\n"
    )
    (tmp_path / "none.py").write_text("class E: ...\n")
    calls = _registrations({f"pkg.{p.stem}": p for p in sorted(tmp_path.glob("*.py"))}, "register_model")
    assert [(module, call.args[0].value) for module, call in calls] == [
        ("pkg.toys", "plain"),
        ("pkg.toys", "still"),
        ("pkg.toys", "named"),
    ]
