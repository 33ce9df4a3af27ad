"""A named catalogue of entries (the model and head registries): one name each, an unknown name an InputError."""

from __future__ import annotations

from typing import Generic, TypeVar

from posecast.errors import unknown_name

__all__ = ["Catalog"]

E = TypeVar("E")


class Catalog(Generic[E]):
    """Entries by name; ``kind`` ("model", "head") names them in errors. A name must be an identifier:
    it also names the config section ``model.<name>``."""

    def __init__(self, kind: str):
        self.kind = kind
        self._entries: dict[str, E] = {}

    def add(self, name: str, entry: E, *, taken: set[str] = frozenset()) -> None:
        if name in self._entries:
            raise ValueError(f"{self.kind} {name!r} is already registered")
        if not name.isidentifier() or name in taken:
            raise ValueError(f"{self.kind} name {name!r} cannot name the config section model.{name}")
        self._entries[name] = entry

    def remove(self, name: str) -> None:
        """Forget ``name`` (tests that register their own entries remove them after)."""
        del self._entries[name]

    def names(self) -> list[str]:
        """The registered names, sorted."""
        return sorted(self._entries)

    def values(self) -> list[E]:
        return [self._entries[name] for name in self.names()]

    def __getitem__(self, name: str) -> E:
        """The entry of ``name``; an unknown name is an InputError listing the registered ones."""
        try:
            return self._entries[name]
        except KeyError:
            raise unknown_name(self.kind, name, self.names()) from None
