"""``posecast`` command line: one module per sub-command, each with ``register(subparsers)``."""

from __future__ import annotations

import argparse
import contextlib
import importlib
import os
import sys
import warnings
from pathlib import Path

from posecast.cli._threads import add_threads_option, announce, choose_threads, command_threads
from posecast.errors import InputError
from posecast.fileio import os_reason

__all__ = ["main", "interrupted"]

# One entry per sub-command module in this package; each defines register(subparsers), which adds
# its parser and sets ``func(args) -> int``.
COMMAND_MODULES = (
    "score",
    "windows",
    "baseline",
    "prepare",
    "render",
    "export",
    "train",
    "evaluate",
    "list_cmd",
    "report",
    "demo",
    "view",
    "import_cmd",
)


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors: ``posecast CMD: error: ...`` and exit 2, no usage block."""

    def error(self, message: str):
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


# What `posecast --help` lists for each module, so that only the module of the command that runs is
# imported (torch and matplotlib take seconds to load). Each equals its register()'s help
# (tests/cli/test_cli_startup.py); a module missing here is imported to be listed.
_SUMMARIES = {
    "score": "score predictions (an .npz with pred and target) with a protocol",
    "windows": "write the windows a protocol scores (seeds, targets, actions) for a model of another codebase",
    "baseline": "score a parameter-free baseline (posecast list models) on a dataset with any protocol",
    "prepare": "convert a raw dataset folder into a memory-mapped training store",
    "render": "draw a sequence, a prediction sample or a checkpoint's prediction as PNG, GIF or MP4",
    "export": "export a sequence or a prediction sample to BVH",
    "train": "train a model from a preset (posecast list presets) or a YAML config",
    "evaluate": "score a trained checkpoint (or run folder) with a protocol",
    "list_cmd": "list the experiment presets or the registered models",
    "report": "compare runs in the paper's layout",
    "demo": "train and compare RNN-SPL, RNN and zero-velocity on built-in synthetic data (no download)",
    "view": "an interactive 3D viewer (one HTML file) of predictions, ground truth and seeds",
    "import_cmd": "turn released weights of another project (siMLPe, LTD, HisRepItself) into a posecast run folder",
}


def command_name(module: str) -> str:
    """The sub-command a module of this package defines (``list_cmd`` → ``list``)."""
    return module.removesuffix("_cmd")


def build_parser(command: str | None = "*") -> argparse.ArgumentParser:
    """The ``posecast`` parser. Only ``command``'s module is imported and registered; every other
    command is listed by its summary. ``"*"`` registers every command (slow: imports them all)."""
    from posecast import __version__

    parser = _Parser(prog="posecast", description="3D human motion prediction with structured prediction layers")
    parser.add_argument("--version", action="version", version=f"posecast {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for module in COMMAND_MODULES:
        name = command_name(module)
        if command in ("*", name) or module not in _SUMMARIES:
            importlib.import_module(f"posecast.cli.{module}").register(sub)
            if name not in _WITHOUT_TORCH:
                add_threads_option(sub.choices[name])
        else:
            sub.add_parser(name, help=_SUMMARIES[module], add_help=False)
    return parser


def _command_in(argv: list[str]) -> str | None:
    """The sub-command named on the command line: the first word that is not an option."""
    return next((word for word in argv if not word.startswith("-")), None)


def _take_overrides(parser: argparse.ArgumentParser, args: argparse.Namespace, extras: list[str]) -> None:
    """Dotted overrides (``KEY=VALUE``) after the options join the command's own list of them."""
    into = getattr(args, "overrides_into", None)
    if into is None or not all("=" in item and not item.startswith("-") for item in extras):
        parser.error(f"unrecognized arguments: {' '.join(extras)}")
    getattr(args, into).extend(extras)


def _one_line_warning(message, category, filename, lineno, file=None, line=None) -> str:
    return f"posecast: warning: {message}\n"


# commands whose --out is a folder (a store, a run, a report); every other --out is a file. A new
# command can say so itself with set_defaults(out_is_folder=True).
_FOLDER_OUTPUTS = ("prepare", "train", "report", "demo", "import")


# commands that start without torch (a listing); every other command computes with torch, with the
# thread count main chooses and announces (--threads N; a command may fix its own with
# set_defaults(torch_threads=N))
_WITHOUT_TORCH = ("list",)


_PATH_ARGUMENTS = ("out", "json", "data", "raw", "pred", "splits", "checkpoint", "input", "resume", "runs", "spec")


def _check_outputs(args: argparse.Namespace) -> list[Path]:
    """Before any work: every ``--json`` file and ``--out`` file or folder can be written.

    Returns the outermost folders of those paths that do not exist yet (what a failed command may
    have to tidy away again).
    """
    from posecast.fileio import check_writable

    for name in _PATH_ARGUMENTS:  # "" would silently mean the current folder
        value = getattr(args, name, None)
        if value == "" or (isinstance(value, list) and "" in value):
            raise InputError(
                f"argument "
                f"{'--' if name in ('out', 'json', 'data', 'raw', 'pred', 'splits', 'checkpoint', 'resume') else ''}"
                f"{name} is empty; give a file or folder"
            )
    outputs = []
    if isinstance(getattr(args, "json", None), str):
        outputs.append(check_writable(args.json, what="--json file").parent)
    out = getattr(args, "out", None)
    if isinstance(out, str) and out:
        folder = bool(getattr(args, "out_is_folder", args.command in _FOLDER_OUTPUTS))
        path = check_writable(out, folder=folder, what=f"--out {'folder' if folder else 'file'}")
        outputs.append(path if folder else path.parent)
    _refuse_overwriting_inputs(args)
    new = []
    for path in outputs:
        top = None
        while not path.exists():
            top, path = path, path.parent
        if top is not None:
            new.append(top)
    return new


def _refuse_overwriting_inputs(args: argparse.Namespace) -> None:
    """``--out`` or ``--json`` naming one of the command's own inputs would destroy it."""
    outputs = {name: getattr(args, name) for name in ("json", "out") if isinstance(getattr(args, name, None), str)}
    for name, out in outputs.items():
        target = Path(out).resolve()
        for key, value in vars(args).items():
            values = value if isinstance(value, list) else [value]
            for item in values:
                if key in ("json", "out", "resume") or not isinstance(item, str) or not item or not _exists(item):
                    continue
                if Path(item).resolve() == target:
                    raise InputError(f"{out}: --{name} names an input of this command ({key}); choose another output")


def _exists(text: str) -> bool:
    """Whether an argument names an existing file or folder; any argument may be no path at all (a ``--label``
    longer than a file name may be: the OS then refuses to look it up)."""
    try:
        return Path(text).exists()
    except OSError:
        return False


def _remove_empty_folders(folders: list[Path]) -> None:
    """After a failure: folders the command created and left empty go again (never a file)."""
    for top in folders:
        if not top.is_dir():
            continue
        for dirpath, _, _ in sorted(os.walk(top), key=lambda item: -len(item[0])):
            with contextlib.suppress(OSError):  # not empty: something was written there; keep it
                os.rmdir(dirpath)


def _fail(command: str, message: str) -> int:
    """Print ``message`` as the one stderr line of a bad-input failure; exit code 2."""
    line = " ".join(message.split())  # one line, whatever the message held
    print(f"posecast {command}: error: {line}", file=sys.stderr)
    return 2


def main(argv: list[str] | None = None) -> int:
    """Run one command. Bad input or a failing environment: one line on stderr, exit code 2; Ctrl-C at any
    point (importing the command's modules included): ``posecast CMD: interrupted``, exit code 130 (128 + SIGINT,
    what a shell reports for a process that SIGINT ended). The process's state is as before the call: the
    warning format the command sets and the torch thread count it chooses are restored when it returns."""
    argv = sys.argv[1:] if argv is None else list(argv)
    try:
        with _one_line_warnings():
            return _main(argv)
    except KeyboardInterrupt:
        return interrupted(_command_in(argv))


def interrupted(command: str | None = None) -> int:
    """Ctrl-C: one stderr line, exit code 130 (128 + SIGINT, as a shell reports a process SIGINT ended)."""
    print(f"posecast{f' {command}' if command else ''}: interrupted", file=sys.stderr)
    return 130


@contextlib.contextmanager
def _one_line_warnings():
    """Warnings as one ``posecast: warning: …`` line while a command runs; the caller's format after it."""
    before = warnings.formatwarning
    warnings.formatwarning = _one_line_warning
    try:
        yield
    finally:
        warnings.formatwarning = before


def _main(argv: list[str]) -> int:
    parser = build_parser(_command_in(argv))
    try:
        args, extras = parser.parse_known_args(argv)
        if extras:
            _take_overrides(parser, args, extras)
    except SystemExit as done:  # --help (0) or a usage error (2), already printed on one line
        return done.code if isinstance(done.code, int) else 2
    if args.command is None:  # bare `posecast`: what it can do
        parser.print_help()
        return 0
    created: list[Path] = []
    try:
        created = _check_outputs(args)
        threads = _thread_choice(args)
    except InputError as err:
        return _fail(args.command, str(err))
    try:
        with contextlib.nullcontext() if threads is None else command_threads(threads):
            code = _run(args)
    except BaseException:
        _remove_empty_folders(created)
        raise
    if code != 0:
        _remove_empty_folders(created)
    elif threads is not None:
        announce(threads)
    return code


def _thread_choice(args: argparse.Namespace):
    """torch's thread count for the command, chosen once here (the libraries leave it alone); None for a
    command without torch."""
    if args.command in _WITHOUT_TORCH:
        return None
    return choose_threads(getattr(args, "threads", None), fixed=getattr(args, "torch_threads", None))


def _run(args: argparse.Namespace) -> int:
    """The command; failures caused by input or environment become one line and exit code 2."""
    try:
        return int(args.func(args) or 0)
    except (InputError, FileNotFoundError) as err:
        return _fail(args.command, str(err))
    except OSError as err:  # the environment: a full disk, a read-only or missing folder, a device
        where = f"{err.filename}: " if err.filename else ""
        return _fail(args.command, f"{where}{os_reason(err)}")
    except UnicodeDecodeError as err:  # a binary file where text was expected, read below the readers
        return _fail(args.command, f"an input file is not UTF-8 text ({err.reason} at byte {err.start})")
    except RecursionError:  # nesting from the input (e.g. a hierarchy thousands of levels deep)
        return _fail(args.command, "an input is nested too deeply to read")
    except MemoryError:
        return _fail(args.command, "out of memory (an input or a config is too large for this machine)")
    except RuntimeError as err:  # torch reports a failed allocation as a RuntimeError; anything else is a bug
        text = str(err)
        if "can't allocate memory" not in text and "out of memory" not in text.lower():
            raise
        detail = text[text.find("you tried") :] if "you tried" in text else text.splitlines()[0]
        return _fail(
            args.command, f"out of memory (an input or a config is too large for this machine): {detail[:160]}"
        )
    except KeyboardInterrupt:
        return interrupted(args.command)
