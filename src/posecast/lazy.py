"""Packages whose public names are imported on first use (PEP 562), so that ``--help`` and listings start
without torch: importing ``posecast.evaluation`` loads nothing, ``posecast.evaluation.score`` loads scoring
(``posecast.api`` re-exports a few names the same way).

A package states where each of its names lives, once::

    __all__, __getattr__, __dir__ = lazy_exports(__name__, {"posecast.evaluation.scoring": ("score", ...)})
"""

from __future__ import annotations

import importlib
import sys
import types
from collections.abc import Callable, Mapping, Sequence

__all__ = ["lazy_exports"]


class _LazyModule(types.ModuleType):
    """A package (or module) whose exported names win over its submodules of the same name.

    The import system binds each imported submodule as an attribute of its package; where the package
    exports a name of that spelling (``posecast.data.prepare``, the function), the exported name is kept,
    as an eager ``from .prepare import prepare`` in the package would have left it.
    """

    def __setattr__(self, name: str, value) -> None:
        if isinstance(value, types.ModuleType) and name in self.__dict__.get("_lazy_homes", ()):
            return
        super().__setattr__(name, value)


def lazy_exports(
    package: str, homes: Mapping[str, Sequence[str]]
) -> tuple[list[str], Callable[[str], object], Callable[[], list[str]]]:
    """``(__all__, __getattr__, __dir__)`` for ``package``: ``homes`` maps a module to the names it exports.

    A name is imported from its module when first asked for and then kept in the package.
    """
    home_of = {name: module for module, names in homes.items() for name in names}
    namespace = sys.modules[package].__dict__
    namespace["_lazy_homes"] = home_of

    def __getattr__(name: str):
        if name not in home_of:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        value = getattr(importlib.import_module(home_of[name]), name)
        namespace[name] = value
        return value

    def __dir__() -> list[str]:
        return sorted({*namespace, *home_of})

    sys.modules[package].__class__ = _LazyModule
    return list(home_of), __getattr__, __dir__
