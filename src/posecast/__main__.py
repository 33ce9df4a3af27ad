"""``python -m posecast`` and the ``posecast`` script: the command line, with Ctrl-C one line from the start.

The script's entry point is :func:`run`, not ``posecast.cli.main``: an entry point's module is imported
before the function is called, so Ctrl-C while the command line's own modules load would end in a
traceback. Here they load inside :func:`run`.
"""

import sys


def run() -> int:
    """Run the command line; Ctrl-C while it loads is ``posecast: interrupted``, exit code 130 (128 + SIGINT)."""
    try:
        from posecast.cli import main

        return main()
    except KeyboardInterrupt:  # before main could take over (importing posecast.cli itself)
        print("posecast: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(run())
