"""The one error type for bad input: the CLI prints its message on one line and exits with code 2."""

__all__ = ["InputError"]


class InputError(ValueError):
    """Bad input from a user: a missing or malformed file, an unknown name, a wrong shape or value.

    The message names the file (where there is one) and the problem, in one line.
    """
