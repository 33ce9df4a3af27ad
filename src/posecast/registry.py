"""The one registry type: named entries of one kind (protocols, metric families, datasets, models, heads).

A :class:`Registry` is a dict in registration order whose :meth:`~Registry.add` refuses a second
entry of a name and whose lookup of an unknown name is an :class:`~posecast.errors.InputError` that
lists the known names and suggests the closest ones.
"""

from __future__ import annotations

import difflib
from collections.abc import Iterable
from typing import TypeVar

from posecast.errors import InputError

__all__ = ["Registry", "unknown_name"]

E = TypeVar("E")


def unknown_name(kind: str, name, known: Iterable[str]) -> str:
    """``unknown protocol 'h36m-3d'; expected one of …; did you mean 'h36m-3d-8'?``"""
    known = sorted(known)
    close = difflib.get_close_matches(str(name), known, n=3, cutoff=0.6)
    hint = f"; did you mean {' or '.join(repr(c) for c in close)}?" if close else ""
    return f"unknown {kind} {name!r}; expected one of {', '.join(known)}{hint}"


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
        raise InputError(unknown_name(self.kind, name, self))
