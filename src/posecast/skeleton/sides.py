"""Left and right sides of a skeleton's joints, read from their names: the one rule of every drawing.

A name is split into words (``LeftUpLeg`` → Left·Up·Leg, ``l_hip`` → l·hip, ``LHand`` → L·Hand,
``hand.R`` → hand·R; a namespace such as ``mixamorig:`` is dropped). The first word that names a
side decides: ``l``/``left`` (any case, also glued on as in ``leftfoot``) is left, ``r``/``right``
right. A lowercase ``l``/``r`` glued to a word, as the CMU ASF names joints (``lhipjoint``,
``rfemur``), counts only where the skeleton has the mirror name too: ``lowerback`` has no
``rowerback`` and stays in the centre.
"""

from __future__ import annotations

import re
from collections.abc import Sequence

__all__ = ["LEFT", "RIGHT", "CENTRE", "joint_sides", "mirror_joints"]

LEFT, RIGHT, CENTRE = 1, -1, 0

# a capitalised or lowercase word with its digits, or a run of capitals not starting a word (the "L" of "LHand")
_WORD = re.compile(r"[A-Z]?[a-z0-9]+|[A-Z]+(?![a-z])")
_OTHER = {"l": "r", "r": "l", "left": "right", "right": "left"}


def _like(word: str, new: str) -> str:
    """``new`` in the letter case of ``word`` (``L`` → ``R``, ``Left`` → ``Right``, ``left`` → ``right``)."""
    return new.upper() if word.isupper() else new.capitalize() if word[0].isupper() else new


def _side_word(name: str, names: frozenset[str]) -> tuple[int, str] | None:
    """``(side, mirror name)`` of ``name``, or None for a centre joint."""
    start = name.rfind(":") + 1  # namespaces ("mixamorig:LeftArm") name no side
    for match in _WORD.finditer(name, start):
        word, low = match.group(), match.group().lower()
        prefix = next((p for p in ("left", "right") if low.startswith(p)), None)
        if low in ("l", "r"):
            prefix = low
        glued = prefix is None and low[0] in "lr" and len(low) > 2 and low[1:].isalpha()
        if glued:
            prefix = low[0]
        if prefix is None:
            continue
        swapped = _like(word[: len(prefix)], _OTHER[prefix]) + word[len(prefix) :]
        mirror = name[: match.start()] + swapped + name[match.end() :]
        if glued and mirror not in names:
            continue
        return (LEFT if prefix[0] == "l" else RIGHT), mirror
    return None


def joint_sides(names: Sequence[str]) -> tuple[int, ...]:
    """:data:`LEFT` (+1), :data:`RIGHT` (−1) or :data:`CENTRE` (0) for each joint name of one skeleton."""
    known = frozenset(names)
    return tuple(found[0] if (found := _side_word(name, known)) else CENTRE for name in names)


def mirror_joints(names: Sequence[str]) -> tuple[int, ...]:
    """For each joint, the index of its mirror image (``l_knee`` ↔ ``r_knee``); a centre joint, or a
    sided one whose mirror name the skeleton lacks, is its own mirror."""
    known, index = frozenset(names), {name: j for j, name in enumerate(names)}
    return tuple(index.get(found[1], j) if (found := _side_word(name, known)) else j for j, name in enumerate(names))
