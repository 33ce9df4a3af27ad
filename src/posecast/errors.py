"""The one error type for bad input: the CLI prints its message on one line and exits with code 2."""

import os
import sys
import warnings

__all__ = ["InputError", "warn", "require_file"]


class InputError(ValueError):
    """Bad input from a user: a missing or malformed file, an unknown name, a wrong shape or value.

    The message names the file (where there is one) and the problem, in one line.
    """


_PACKAGE_DIR = os.path.dirname(os.path.abspath(__file__))


def warn(message: str) -> None:
    """A UserWarning that points at the caller's own line, outside posecast (the line Python prints with it)."""
    level, frame = 2, sys._getframe(1)  # stacklevel 2: the caller of warn()
    while frame is not None and os.path.abspath(frame.f_code.co_filename).startswith(_PACKAGE_DIR + os.sep):
        level, frame = level + 1, frame.f_back
    warnings.warn(message, UserWarning, stacklevel=level)


def require_file(path) -> None:
    """An :class:`InputError` unless ``path`` is a file: "a folder, not a file" or "file not found"."""
    if os.path.isdir(path):
        raise InputError(f"{path}: a folder, not a file")
    if not os.path.isfile(path):
        raise InputError(f"{path}: file not found")


def all_finite(x) -> bool:
    """Whether the tensor ``x`` holds no NaN or Inf. One sum decides in the common case (a NaN or Inf
    makes it non-finite), without ``isfinite``'s temporaries (1.7× the input's bytes for float32)."""
    if x.numel() == 0 or bool(x.sum().isfinite()):
        return True
    return bool(x.isfinite().all())  # the sum may overflow although every value is finite
