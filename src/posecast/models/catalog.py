"""The model and head registries: a :class:`~posecast.registry.Registry` whose names also name config sections,
filled with its built-in entries on first read."""

from __future__ import annotations

import importlib
from collections.abc import Callable, Sequence
from typing import TypeVar

from posecast.registry import Registry

__all__ = ["Catalog"]

E = TypeVar("E")


class Catalog(Registry[E]):
    """Entries by name, listed sorted; ``kind`` ("model", "head") names them in errors. A name must be an
    identifier: it also names the config section ``model.<name>``. ``builtins()`` names the modules whose
    import registers the built-in entries (``models.manifest``); :meth:`loaded` imports them once."""

    def __init__(self, kind: str, *, builtins: Callable[[], Sequence[str]] = tuple):
        super().__init__(kind)
        self._builtins, self._loaded = builtins, False

    def loaded(self) -> Catalog[E]:
        """This catalog with the built-in entries in it (their modules are imported on the first call)."""
        if not self._loaded:
            self._loaded = True  # first: a module being imported registers through add(), not here
            for module in self._builtins():
                importlib.import_module(module)
        return self

    def add(self, name: str, entry: E, *, taken: set[str] = frozenset()) -> E:
        if not name.isidentifier() or name in taken:
            raise ValueError(f"{self.kind} name {name!r} cannot name the config section model.{name}")
        return super().add(name, entry)

    def remove(self, name: str) -> None:
        """Forget ``name`` (tests that register their own entries remove them after)."""
        del self[name]

    def names(self) -> list[str]:
        """The registered names, sorted."""
        return sorted(self)
