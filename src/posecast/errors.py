"""The one error type for bad input: the CLI prints its message on one line and exits with code 2."""

import difflib
import os
import sys
import warnings

__all__ = ["InputError", "warn", "require_file", "did_you_mean", "check_choice", "unknown_name", "all_finite"]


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


def did_you_mean(name, known) -> str:
    """`` (did you mean 'y'?)`` with the name of ``known`` closest to ``name`` (``difflib``), else ``""``."""
    close = difflib.get_close_matches(str(name), [str(k) for k in known], n=1, cutoff=0.6)
    return f" (did you mean {close[0]!r}?)" if close else ""


def check_choice(key: str, value, known) -> None:
    """A config value that must be one of ``known``, else one line: ``data.dataset='h36' (did you mean 'h36m'?);
    expected one of [...]``."""
    known = list(known)
    if value not in known:
        raise InputError(f"{key}={value!r}{did_you_mean(value, known)}; expected one of {known}")


def unknown_name(kind: str, name, known, *, listing: str | None = None) -> InputError:
    """The error of every registry for a name it lacks: ``unknown <kind> 'x' (did you mean 'y'?); <listing>``.

    ``known``: the registered names; ``listing`` replaces the default "expected one of a, b, c" (for long lists).
    """
    known = [str(k) for k in known]
    listing = listing or f"expected one of {', '.join(known)}"
    return InputError(f"unknown {kind} {name!r}{did_you_mean(name, known)}; {listing}")


def all_finite(x) -> bool:
    """Whether the tensor ``x`` holds no NaN or Inf. One sum decides in the common case (a NaN or Inf
    makes it non-finite), without ``isfinite``'s temporaries (1.7× the input's bytes for float32)."""
    if x.numel() == 0 or bool(x.sum().isfinite()):
        return True
    return bool(x.isfinite().all())  # the sum may overflow although every value is finite
