"""The built-in models and heads read from their source files, without importing them (no torch).

Each model file's ``@register_model(...)`` stays the one home of its name, baseline flag and
representations; this module reads those decorator arguments with :mod:`ast` (a few milliseconds), so
``posecast baseline --help``, ``view --baseline`` and ``posecast list models`` answer without loading torch.
The registry imports :func:`model_modules` / :func:`head_modules` to fill itself
(``tests/models/test_manifest.py`` checks that this view equals the registry).
"""

from __future__ import annotations

import ast
import functools
import sys
from dataclasses import dataclass
from pathlib import Path

__all__ = ["ModelInfo", "builtin_models", "known_models", "known_baselines", "model_modules", "head_modules"]

_HERE = Path(__file__).resolve().parent


@dataclass(frozen=True)
class ModelInfo:
    """What a built-in model's ``@register_model`` says."""

    name: str
    module: str  # the module that registers it (importing it registers the model)
    baseline: bool
    representations: tuple[str, ...] | None  # None: not a literal in the source (only the registry knows)

    @property
    def baseline_name(self) -> str:
        """The command-line name of a baseline (``zero_velocity`` → ``zero-velocity``), as ``ModelEntry``'s."""
        return self.name.replace("_", "-")


def _registrations(folder: Path, package: str, decorator: str) -> list[tuple[str, ast.Call]]:
    """``(module, decorator call)`` of every ``@decorator(...)`` on a top-level definition in ``folder``'s files."""
    found = []
    for path in sorted(folder.glob("*.py")):
        if decorator not in path.read_text():  # most files never name it: no parse
            continue
        for node in ast.parse(path.read_text()).body:
            for call in getattr(node, "decorator_list", ()):
                func = getattr(call, "func", None)
                if isinstance(call, ast.Call) and decorator in (getattr(func, "id", None), getattr(func, "attr", None)):
                    found.append((f"{package}.{path.stem}", call))
    return found


def _literal(call: ast.Call, key: str, default):
    value = next((kw.value for kw in call.keywords if kw.arg == key), None)
    if value is None:
        return default
    try:
        return ast.literal_eval(value)
    except ValueError:  # a name or an expression: not readable without running the file
        return None


@functools.cache
def builtin_models() -> dict[str, ModelInfo]:
    """``{name: ModelInfo}`` of every ``@register_model`` in the files of ``posecast.models``, sorted by name."""
    from posecast.skeleton.skeleton import REPRESENTATIONS  # the decorator's default: every representation

    models = {}
    for module, call in _registrations(_HERE, "posecast.models", "register_model"):
        name = ast.literal_eval(call.args[0])
        reps = _literal(call, "representations", tuple(REPRESENTATIONS))
        models[name] = ModelInfo(name, module, bool(_literal(call, "baseline", False)), reps and tuple(reps))
    return dict(sorted(models.items()))


def model_modules() -> tuple[str, ...]:
    """The modules that register the built-in models."""
    return tuple(dict.fromkeys(info.module for info in builtin_models().values()))


@functools.cache
def head_modules() -> tuple[str, ...]:
    """The modules that register the built-in heads (``@register_head`` in ``posecast.models.heads``)."""
    found = _registrations(_HERE / "heads", "posecast.models.heads", "register_head")
    return tuple(dict.fromkeys(module for module, _ in found))


def known_models() -> dict[str, ModelInfo]:
    """The built-in models, and where this process has loaded the registry (torch is in already), every
    registered model as the registry holds it (one registered at run time too), sorted by name."""
    registry = sys.modules.get("posecast.models.registry")
    if registry is None:
        return builtin_models()
    entries = (registry.model_entry(name) for name in registry.list_models())
    return {e.name: ModelInfo(e.name, e.cls.__module__, e.baseline, e.representations) for e in entries}


def known_baselines() -> list[str]:
    """The command-line names of :func:`known_models`' baselines, sorted (what ``posecast baseline`` runs)."""
    return sorted(info.baseline_name for info in known_models().values() if info.baseline)
