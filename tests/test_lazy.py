"""posecast.lazy: a package's public names load on first use, and each one still works."""

from __future__ import annotations

import importlib
import subprocess
import sys
import types
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "src" / "posecast"

#: every package whose __init__ states its names with lazy_exports (found, not listed by hand)
LAZY = sorted(
    ".".join(("posecast", *path.parent.relative_to(PACKAGE).parts))
    for path in PACKAGE.rglob("__init__.py")
    if "lazy_exports(" in path.read_text()
)


def test_the_packages_are_found():
    assert {"posecast.evaluation", "posecast.data", "posecast.models", "posecast.skeleton"} <= set(LAZY)


@pytest.mark.parametrize("package", LAZY)
def test_every_exported_name_resolves_and_is_listed(package):
    module = importlib.import_module(package)
    assert module.__all__ and len(set(module.__all__)) == len(module.__all__)
    for name in module.__all__:
        value = getattr(module, name)
        assert not isinstance(value, types.ModuleType), f"{package}.{name} is a module"
        assert name in dir(module)
    with pytest.raises(AttributeError, match="no attribute 'no_such_name'"):
        module.no_such_name  # noqa: B018


def _fresh(code: str) -> str:
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.strip()


def test_importing_the_packages_loads_nothing_heavy():
    imports = "\n".join(f"import {package}" for package in LAZY)
    heavy = ("torch", "roma", "matplotlib")
    assert _fresh(f"import sys\n{imports}\nprint([m for m in {heavy!r} if m in sys.modules])") == "[]"


def test_from_import_and_a_name_shared_with_its_submodule():
    # posecast.data.prepare is the function, also once the submodule of that name has been imported
    code = (
        "import posecast.data.prepare\n"
        "import posecast.data as data\n"
        "from posecast.data import prepare\n"
        "from posecast.data.prepare import prepare as home\n"
        "from posecast.evaluation import score\n"
        "print(data.prepare is prepare is home, callable(score), type(prepare).__name__)\n"
    )
    assert _fresh(code) == "True True function"
