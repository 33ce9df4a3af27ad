"""models.manifest: the built-in models read from their ``@register_model`` lines without torch equal the registry."""

from __future__ import annotations

import subprocess
import sys

import pytest

from posecast.models import list_heads, model_entry
from posecast.models.heads import head_entry
from posecast.models.manifest import _registrations, builtin_models, head_modules, known_baselines, model_modules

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
    calls = _registrations(tmp_path, "pkg", "register_model")
    assert [(module, call.args[0].value) for module, call in calls] == [
        ("pkg.toys", "plain"),
        ("pkg.toys", "still"),
        ("pkg.toys", "named"),
    ]
