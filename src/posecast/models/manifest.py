"""The built-in models and heads read from their source files, without importing them (no torch).

:mod:`posecast.models.catalog` lists the built-in files by its imports, and each model file's
``@register_model(...)`` stays the one home of its name, baseline flag, representations and released
weights; this module reads both with :mod:`ast` (a few milliseconds), so ``posecast baseline --help``,
``view --baseline``, ``posecast import --help`` and ``posecast list models`` answer without loading torch
(``tests/models/test_manifest.py`` checks that this view equals the registry).
"""

from __future__ import annotations

import ast
import functools
import sys
from dataclasses import dataclass
from pathlib import Path

__all__ = [
    "ModelInfo",
    "builtin_models",
    "known_models",
    "known_baselines",
    "known_importers",
    "model_modules",
    "head_modules",
]

_HERE = Path(__file__).resolve().parent
_PACKAGE = "posecast.models"


@dataclass(frozen=True)
class ModelInfo:
    """What a built-in model's ``@register_model`` says."""

    name: str
    module: str  # the module that registers it (importing it registers the model)
    baseline: bool
    representations: tuple[str, ...] | None  # None: not a literal in the source (only the registry knows)
    import_preset: str | None = None  # ``importer=Importer(preset=...)``: the preset ``posecast import`` writes

    @property
    def baseline_name(self) -> str:
        """The command-line name of a baseline (``zero_velocity`` → ``zero-velocity``), as ``ModelEntry``'s."""
        return self.name.replace("_", "-")


def _file(module: str) -> Path:
    return _HERE.joinpath(*module.removeprefix(f"{_PACKAGE}.").split(".")).with_suffix(".py")


@functools.cache
def _catalog_modules() -> tuple[str, ...]:
    """The modules ``models/catalog.py`` imports, in the order it names them."""
    modules = []
    for node in ast.parse((_HERE / "catalog.py").read_text()).body:
        if isinstance(node, ast.ImportFrom) and node.module and node.module.startswith(_PACKAGE):
            modules += [f"{node.module}.{alias.name}" for alias in node.names]
        elif isinstance(node, ast.Import):
            modules += [alias.name for alias in node.names if alias.name.startswith(f"{_PACKAGE}.")]
    return tuple(modules)


def _registrations(paths, decorator: str) -> list[tuple[str, ast.Call]]:
    """``(module, decorator call)`` of every ``@decorator(...)`` on a top-level definition in ``paths``
    (``{module: file}``)."""
    found = []
    for module, path in paths.items():
        text = path.read_text()
        if decorator not in text:  # most files never name it: no parse
            continue
        for node in ast.parse(text).body:
            for call in getattr(node, "decorator_list", ()):
                func = getattr(call, "func", None)
                if isinstance(call, ast.Call) and decorator in (getattr(func, "id", None), getattr(func, "attr", None)):
                    found.append((module, call))
    return found


def _keyword(call: ast.Call, key: str):
    return next((kw.value for kw in call.keywords if kw.arg == key), None)


def _literal(call: ast.Call, key: str, default):
    value = _keyword(call, key)
    if value is None:
        return default
    try:
        return ast.literal_eval(value)
    except ValueError:  # a name or an expression: not readable without running the file
        return None


def _import_preset(call: ast.Call) -> str | None:
    """The literal ``preset=`` of an ``importer=Importer(...)`` argument (None: the model has no importer)."""
    importer = _keyword(call, "importer")
    return None if not isinstance(importer, ast.Call) else _literal(importer, "preset", None)


@functools.cache
def builtin_models() -> dict[str, ModelInfo]:
    """``{name: ModelInfo}`` of every ``@register_model`` in the files the catalog imports, sorted by name."""
    from posecast.skeleton.skeleton import REPRESENTATIONS  # here: it loads numpy, which a help text needs not

    models = {}
    paths = {module: _file(module) for module in _catalog_modules()}
    for module, call in _registrations(paths, "register_model"):
        name = ast.literal_eval(call.args[0])
        reps = _literal(call, "representations", tuple(REPRESENTATIONS))
        baseline = bool(_literal(call, "baseline", False))
        models[name] = ModelInfo(name, module, baseline, reps and tuple(reps), _import_preset(call))
    return dict(sorted(models.items()))


def model_modules() -> tuple[str, ...]:
    """The modules that register the built-in models."""
    return tuple(dict.fromkeys(info.module for info in builtin_models().values()))


@functools.cache
def head_modules() -> tuple[str, ...]:
    """The modules of the catalog that register the built-in heads (``@register_head``)."""
    found = _registrations({module: _file(module) for module in _catalog_modules()}, "register_head")
    return tuple(dict.fromkeys(module for module, _ in found))


def known_models() -> dict[str, ModelInfo]:
    """The built-in models, and where this process has loaded the registry (torch is in already), every
    registered model as the registry holds it (one registered at run time too), sorted by name."""
    registry = sys.modules.get("posecast.models.registry")
    if registry is None or not registry.MODELS.is_loaded:
        return builtin_models()
    entries = (registry.model_entry(name) for name in registry.list_models())
    return {
        e.name: ModelInfo(e.name, e.cls.__module__, e.baseline, e.representations, e.importer and e.importer.preset)
        for e in entries
    }


def known_baselines() -> list[str]:
    """The command-line names of :func:`known_models`' baselines, sorted (what ``posecast baseline`` runs)."""
    return sorted(info.baseline_name for info in known_models().values() if info.baseline)


def known_importers() -> dict[str, str]:
    """``{model name: preset}`` of the models whose released weights ``posecast import`` reads, sorted."""
    return {name: info.import_preset for name, info in known_models().items() if info.import_preset is not None}
