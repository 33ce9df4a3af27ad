"""The values a joint takes in each rotation representation (no torch: the command line's choices read it)."""

__all__ = ["REPRESENTATION_SIZES"]

#: values a joint takes in each representation (docs/representations.md#the-representations).
REPRESENTATION_SIZES = {"rotmat": 9, "quat": 4, "expmap": 3}
