"""The one registry type: named entries of one kind (datasets, protocols, metric families, window samplers,
models, heads, a family's metrics).

A :class:`Registry` maps names to entries in registration order. :meth:`~Registry.add` refuses a second
entry of a name; looking up an unknown name is an :class:`~posecast.errors.InputError` that lists the known
names and suggests the closest one (:func:`posecast.errors.unknown_name`). The registered name lives in the
registry (and on the entry where the entry has a ``name``): nothing is written into the registered object.

Built-in entries are registered by the modules that define them (a format module registers its dataset, a
model file its model). A registry names those modules (``builtins``) and imports them on its first read, so
importing the registry module itself loads nothing and a registry is never read half filled: it counts as
loaded only once every one of those imports has succeeded. A failed import propagates; the next read tries
again (Python forgets the failed module), and an entry that the failed module had registered before it
failed is then replaced, not refused as a duplicate.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Iterator, Mapping, MutableMapping, Sequence
from types import MappingProxyType
from typing import TypeVar

from posecast.errors import unknown_name

__all__ = ["Registry"]

E = TypeVar("E")

_MISSING = object()


class Registry(MutableMapping[str, E]):
    """Entries of one ``kind`` by name (a mutable mapping, so tests may add, swap and remove their own entries).

    ``entries``: built-in entries given as data, ``{name: entry}`` (a family's metrics). ``builtins``: the
    modules whose import registers the built-in entries defined elsewhere (or a function that names them),
    imported on the first read. ``check_name(name)``: raises a ``ValueError`` for a name this registry
    cannot take (the model and head names also name config sections).
    """

    def __init__(
        self,
        kind: str,
        entries: Mapping[str, E] | None = None,
        *,
        builtins: Sequence[str] | Callable[[], Sequence[str]] = (),
        check_name: Callable[[str], None] | None = None,
    ):
        self.kind = kind
        self._entries: dict[str, E] = {}
        self._builtins = builtins
        self._check_name = check_name
        self._loaded = not builtins
        self._loading = False
        self._stale: set[str] = set()  # names a failed load registered: its retry may register them again
        for name, entry in (entries or {}).items():
            self.add(name, entry)

    # ---------------------------------------------------------------------------------- built-ins

    def loaded(self) -> Registry[E]:
        """This registry with its built-in entries in it (their modules are imported on the first call)."""
        if self._loaded or self._loading:  # while loading, a module being imported sees what is there so far
            return self
        self._loading = True
        before = set(self._entries)
        try:
            modules = self._builtins() if callable(self._builtins) else self._builtins
            for module in modules:
                importlib.import_module(module)
        except BaseException:
            self._stale |= set(self._entries) - before
            raise
        finally:
            self._loading = False
        self._loaded, self._stale = True, set()
        return self

    @property
    def is_loaded(self) -> bool:
        """Whether every built-in module has been imported (a read imports them)."""
        return self._loaded

    # ---------------------------------------------------------------------------------- writing

    def add(self, name: str, entry: E) -> E:
        """Register ``entry`` under ``name``; a name registered already is an error (a ValueError: a bug)."""
        if self._check_name is not None:
            self._check_name(name)
        if name in self._entries and name not in self._stale:
            raise ValueError(f"{self.kind} {name!r} is already registered")
        self._stale.discard(name)
        self._entries[name] = entry
        return entry

    def remove(self, name: str) -> None:
        """Forget ``name`` (tests that register their own entries remove them after); an unknown name is an error."""
        self.loaded()
        if name not in self._entries:
            raise unknown_name(self.kind, name, self.names())
        del self._entries[name]

    def __setitem__(self, name: str, entry: E) -> None:
        """Put ``entry`` under ``name``, replacing one there (a test swapping an entry for a spy; ``add`` refuses)."""
        if self._check_name is not None:
            self._check_name(name)
        self.loaded()._entries[name] = entry

    def __delitem__(self, name: str) -> None:
        self.remove(name)

    def pop(self, name: str, default=_MISSING) -> E:
        """Remove ``name`` and return its entry; ``default`` where it is not registered (else an error)."""
        self.loaded()
        if name not in self._entries:
            if default is _MISSING:
                raise unknown_name(self.kind, name, self.names())
            return default
        return self._entries.pop(name)

    # ---------------------------------------------------------------------------------- reading

    def __getitem__(self, name: str) -> E:
        entries = self.loaded()._entries
        try:
            return entries[name]
        except (KeyError, TypeError):  # TypeError: not a name at all (a list, a dict)
            raise unknown_name(self.kind, name, self.names()) from None

    def get(self, name: str, default=None):
        try:
            return self.loaded()._entries.get(name, default)
        except TypeError:  # unhashable: no entry has that name
            return default

    def __contains__(self, name) -> bool:
        try:
            return name in self.loaded()._entries
        except TypeError:
            return False

    def __iter__(self) -> Iterator[str]:
        return iter(list(self.loaded()._entries))

    def __len__(self) -> int:
        return len(self.loaded()._entries)

    def names(self) -> list[str]:
        """The registered names, sorted."""
        return sorted(self.loaded()._entries)

    def registered(self) -> Mapping[str, E]:
        """The entries registered so far, without importing the built-in modules (a read-only view): what a
        check made while those modules are being imported may ask."""
        return MappingProxyType(self._entries)

    def __repr__(self) -> str:
        return f"Registry({self.kind!r}, {list(self._entries)})"
