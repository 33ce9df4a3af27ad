"""The model and head registries: a :class:`~posecast.registry.Registry` whose names also name config sections."""

from __future__ import annotations

from typing import TypeVar

from posecast.registry import Registry

__all__ = ["Catalog"]

E = TypeVar("E")


class Catalog(Registry[E]):
    """Entries by name, listed sorted; ``kind`` ("model", "head") names them in errors. A name must be an
    identifier: it also names the config section ``model.<name>``."""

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
