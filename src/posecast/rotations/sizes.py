"""The values a joint takes in each rotation representation (no torch: the command line's choices read it)."""

__all__ = ["REPRESENTATION_SIZES"]

#: values a joint takes in each representation (SPEC §2).
REPRESENTATION_SIZES = {"rotmat": 9, "quat": 4, "expmap": 3}
