"""The one registry type: named entries of one kind (protocols, metric families, datasets, models, heads).

A :class:`Registry` is a dict in registration order whose :meth:`~Registry.add` refuses a second
entry of a name and whose lookup of an unknown name is an :class:`~posecast.errors.InputError` that
lists the known names and suggests the closest one (:func:`posecast.errors.unknown_name`).
"""

from __future__ import annotations

from typing import TypeVar

from posecast.errors import unknown_name

__all__ = ["Registry"]

E = TypeVar("E")


class Registry(dict[str, E]):
    """Entries of one ``kind`` by name (a dict, so tests may add and remove their own entries)."""

    def __init__(self, kind: str):
        super().__init__()
        self.kind = kind

    def add(self, name: str, entry: E) -> E:
        """Register ``entry`` under ``name``; a name registered already is an error (a ValueError: a bug)."""
        if name in self:
            raise ValueError(f"{self.kind} {name!r} is already registered")
        self[name] = entry
        return entry

    def __missing__(self, name) -> E:
        raise unknown_name(self.kind, name, sorted(self))
