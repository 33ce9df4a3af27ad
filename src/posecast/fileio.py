"""Small file helpers shared by every layer: atomic writes, output checks, locks and readable loading errors.

Every failure caused by the user's files or environment (a folder that cannot be written, a full
disk, a damaged checkpoint, a run folder in use) is an :class:`~posecast.errors.InputError` whose
one-line message names the path and the reason.
"""

from __future__ import annotations

import errno
import io
import json
import os
import pickle
import shutil
import tempfile
import threading
from collections.abc import Mapping
from contextlib import contextmanager, suppress
from pathlib import Path
from typing import BinaryIO

import numpy as np

from posecast.errors import InputError

__all__ = [
    "TEMP_SUFFIX",
    "LockedError",
    "WriteError",
    "atomic_folder",
    "atomic_output",
    "atomic_write_bytes",
    "atomic_write_text",
    "check_writable",
    "clean_temp_files",
    "current_umask",
    "exclusive_lock",
    "load_npz",
    "load_npz_pickle",
    "load_numpy_pickle",
    "load_restricted_pickle",
    "lock_holder",
    "npz_problem",
    "numpy_pickle_globals",
    "RestrictedUnpickler",
    "load_torch_file",
    "os_reason",
    "save_torch_file",
    "write_json",
]

TEMP_SUFFIX = ".tmp"  # atomic writes go to ".<name>.<random>.tmp" beside their target
_umask_lock = threading.Lock()


class LockedError(InputError):
    """A run folder or store is being written by another process."""


class WriteError(InputError, OSError):
    """An output could not be written (a full disk, a read-only folder): an :class:`InputError` for
    the CLI (one line, exit 2), and still an ``OSError`` for code that catches those."""


def os_reason(err: OSError) -> str:
    """The OS's words for ``err`` ("No space left on device"), without the temporary file's name."""
    return err.strerror or (errno.errorcode.get(err.errno, "") if err.errno else "") or str(err) or type(err).__name__


def current_umask() -> int:
    with _umask_lock:  # os.umask can only be read by setting it
        mask = os.umask(0o022)
        os.umask(mask)
    return mask


def _new_file_mode(path: Path) -> int:
    """The mode a plain ``open(path, "w")`` would give: the replaced file's, else 0666 less the umask."""
    try:
        return path.stat().st_mode & 0o7777
    except OSError:
        return 0o666 & ~current_umask()


def atomic_write_bytes(path: str | Path, data: bytes) -> None:
    """Write ``data`` to ``path`` through a temporary file and ``os.replace``: readers see the old or the
    new file, never half of one.

    The file keeps the mode of the file it replaces (a new one: the umask's). A failure (a full
    disk, a read-only folder) leaves ``path`` as it was, removes the temporary file and raises
    :class:`InputError` naming ``path`` and the OS's reason.
    """
    path = Path(path)
    tmp = None
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=TEMP_SUFFIX)
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            os.fchmod(f.fileno(), _new_file_mode(path))
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except OSError as err:
        if tmp is not None:
            Path(tmp).unlink(missing_ok=True)
        raise WriteError(f"{path}: cannot write ({os_reason(err)})") from None
    except BaseException:
        if tmp is not None:
            Path(tmp).unlink(missing_ok=True)
        raise


@contextmanager
def atomic_output(path: str | Path):
    """For writers that want a file name (matplotlib, ffmpeg): yield a temporary path beside ``path``
    with the same suffix; on success it replaces ``path`` (keeping the mode, as
    :func:`atomic_write_bytes`), on any failure it is removed and ``path`` stays as it was."""
    path = Path(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=f"{TEMP_SUFFIX}{path.suffix}")
        os.close(fd)
    except OSError as err:
        raise WriteError(f"{path}: cannot write ({os_reason(err)})") from None
    try:
        yield Path(tmp)
        fd = os.open(tmp, os.O_RDONLY)
        try:
            os.fchmod(fd, _new_file_mode(path))
            os.fsync(fd)
        finally:
            os.close(fd)
        os.replace(tmp, path)
    except OSError as err:
        Path(tmp).unlink(missing_ok=True)
        raise WriteError(f"{path}: cannot write ({os_reason(err)})") from None
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


@contextmanager
def atomic_folder(path: str | Path):
    """For writers of several files that belong together (a report): yield an empty temporary folder, written
    whole into ``path`` on success or not at all.

    A new ``path`` is the temporary folder (its sibling) renamed into place; an existing folder gets each file
    replaced (``os.replace``, which needs no space, so a full disk fails while ``path`` is still as it was;
    its other files stay). On any failure the temporary folder goes and ``path`` is unchanged; a
    :class:`WriteError` names the file under ``path`` that could not be written.
    """
    path = Path(path)
    existed = path.is_dir()
    try:
        (path if existed else path.parent).mkdir(parents=True, exist_ok=True)
        tmp = Path(tempfile.mkdtemp(prefix=f".{path.name}.", suffix=TEMP_SUFFIX, dir=path if existed else path.parent))
        os.chmod(tmp, 0o777 & ~current_umask())  # mkdtemp makes it private; the result is an ordinary folder
    except OSError as err:
        raise WriteError(f"{path}: cannot write ({os_reason(err)})") from None
    try:
        yield tmp
        if not existed:
            os.rename(tmp, path)
            return
        items = sorted(tmp.iterdir())
        for item in items:  # before the first replace: a folder where a file goes would stop it halfway
            if (path / item.name).is_dir() and not item.is_dir():
                raise WriteError(f"{path / item.name}: cannot write: a folder of that name exists")
        for item in items:
            os.replace(item, path / item.name)
        tmp.rmdir()
    except OSError as err:
        shutil.rmtree(tmp, ignore_errors=True)
        raise WriteError(
            str(err).replace(str(tmp), str(path))
            if isinstance(err, WriteError)
            else f"{path}: cannot write ({os_reason(err)})"
        ) from None
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise


def atomic_write_text(path: str | Path, text: str) -> None:
    atomic_write_bytes(path, text.encode())


def write_json(path: str | Path, obj) -> None:
    """``obj`` as JSON, atomically; NaN and infinity are refused (they are no JSON: ``Infinity`` breaks readers)."""
    try:
        text = json.dumps(obj, indent=1, allow_nan=False)
    except ValueError as err:
        raise InputError(
            f"{path}: not written: the result holds NaN or infinite numbers ({_first_line(err)})"
        ) from None
    atomic_write_text(path, text + "\n")


def check_writable(path: str | Path, *, folder: bool = False, what: str = "output") -> Path:
    """Fail early, before any work, where ``path`` cannot be written.

    ``folder``: ``path`` is a folder to create or write into (a run folder, a store), else a file.
    Checks that a file is not a folder (and the other way round), that no file stands where a
    parent folder must be, and that a temporary file can be created where the output will go.
    Raises :class:`InputError` naming the path and the reason; returns ``path``.
    """
    path = Path(path)
    try:
        exists = path.exists() or path.is_symlink()
    except OSError as err:  # a name longer than the file system allows (ENAMETOOLONG), a loop of links
        raise InputError(f"{path}: cannot write the {what} ({os_reason(err)})") from None
    if exists:
        if folder and not path.is_dir():
            raise InputError(f"{path}: the {what} must be a folder, but a file of that name exists")
        if not folder and path.is_dir():
            raise InputError(f"{path}: the {what} must be a file, but it is a folder")
    probe = path if (folder and path.is_dir()) else path.parent
    while not probe.exists():  # the nearest folder that exists; the rest is created later
        probe = probe.parent
    if not probe.is_dir():
        raise InputError(f"{path}: cannot write the {what}: {probe} is a file, not a folder")
    try:
        fd, tmp = tempfile.mkstemp(dir=probe, prefix=".posecast-write-check.")  # no .tmp: no cleaner takes it
        os.close(fd)
        Path(tmp).unlink(missing_ok=True)
    except OSError as err:
        raise InputError(f"{path}: cannot write the {what} in {probe} ({os_reason(err)})") from None
    return path


def clean_temp_files(
    folder: str | Path, *, patterns: tuple[str, ...] = (f".*{TEMP_SUFFIX}", f".*{TEMP_SUFFIX}.*")
) -> list[Path]:
    """Remove leftovers of killed writers in ``folder`` (files or folders matching ``patterns``).

    Call it only while holding the folder's :func:`exclusive_lock`: then every match is an
    orphan of an earlier, dead process, never a file another process is still writing.
    """
    folder = Path(folder)
    removed = []
    if not folder.is_dir():
        return removed
    for pattern in patterns:
        for item in folder.glob(pattern):
            if item.name.endswith(".lock"):
                continue
            try:
                if item.is_dir() and not item.is_symlink():
                    shutil.rmtree(item)
                else:
                    item.unlink()
                removed.append(item)
            except OSError:
                pass  # another cleaner got there first, or it is not ours to remove
    return removed


def lock_holder(lock_file: str | Path) -> str | None:
    """Who holds :func:`exclusive_lock` on ``lock_file`` now, without taking it: ``"pid N"`` (or ``"a process"``
    where the file names none), or None where no process holds it (no file, or one a dead process left)."""
    import fcntl

    try:
        fd = os.open(lock_file, os.O_RDONLY)
    except OSError:  # no lock file: nobody holds it (a holder's file may be unreadable: then it is no posecast's)
        return None
    try:
        fcntl.flock(fd, fcntl.LOCK_SH | fcntl.LOCK_NB)
    except BlockingIOError:
        holder = os.pread(fd, 32, 0).decode(errors="replace").strip()
        return f"pid {holder}" if holder.isdigit() else "a process"
    except OSError:
        return None
    finally:
        os.close(fd)  # also releases the shared lock taken for the look
    return None


@contextmanager
def exclusive_lock(lock_file: str | Path, *, what: str):
    """Hold an exclusive ``flock`` on ``lock_file`` for the block; ``what`` names the locked thing.

    A second process gets :class:`LockedError` at once (no waiting). The OS releases the lock when
    its process ends, however it ends, so the lock file a killed process left is no obstacle: the
    next process locks it again. On a normal exit the file is removed (while still locked; a
    process that opened it meanwhile sees it is no longer the file at that path and starts over).
    """
    import fcntl  # here, as every import of this module's functions: `import posecast` stays light

    lock_file = Path(lock_file)
    for _ in range(100):
        try:
            lock_file.parent.mkdir(parents=True, exist_ok=True)
            fd = os.open(lock_file, os.O_RDWR | os.O_CREAT, 0o666 & ~current_umask())
        except OSError as err:
            raise InputError(f"{lock_file}: cannot create the lock file of {what} ({os_reason(err)})") from None
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = os.pread(fd, 32, 0).decode(errors="replace").strip()
            os.close(fd)
            by = f" (pid {holder})" if holder.isdigit() else ""
            raise LockedError(
                f"{what} is in use by another posecast process{by}; wait for it to finish (lock file {lock_file})"
            ) from None
        try:
            current = os.stat(lock_file).st_ino
        except FileNotFoundError:
            current = None
        if current == os.fstat(fd).st_ino:
            break
        os.close(fd)  # the holder removed this file as we locked it: lock the new one
    else:
        raise LockedError(f"{what}: could not take the lock {lock_file}")
    try:
        os.ftruncate(fd, 0)
        os.pwrite(fd, f"{os.getpid()}\n".encode(), 0)
        yield lock_file
    finally:
        with suppress(OSError):
            lock_file.unlink(missing_ok=True)
        os.close(fd)  # releases the lock


def load_torch_file(
    path: str | Path, *, what: str = "checkpoint", format: str | None = None, map_location="cpu"
) -> dict:
    """``torch.load(path, weights_only=True)`` of a posecast file, any failure an :class:`InputError` naming it.

    Nothing in the file can run code (``weights_only``); an empty, truncated or foreign file, or
    one that is no dict (or whose ``format`` is not ``format``), is reported as such.
    """
    import pickle  # here: the torch files alone load torch

    import torch

    path = Path(path)
    if path.is_dir():
        raise InputError(f"{path}: a folder, not a {what} file")
    if not path.is_file():
        raise InputError(f"{path}: no such {what}")
    if path.stat().st_size == 0:
        raise InputError(f"{path}: empty file (0 bytes), not a posecast {what}")
    try:
        obj = torch.load(path, map_location=map_location, weights_only=True)
    except pickle.UnpicklingError:  # garbage, or objects and code that weights_only refuses to build or run
        raise InputError(
            f"{path}: not a posecast {what} (not a torch file of plain tensors and numbers; nothing in it was run)"
        ) from None
    except (
        EOFError,
        RuntimeError,
        OSError,
        ValueError,
        TypeError,
        KeyError,
        AttributeError,
        ImportError,
        UnicodeDecodeError,
        IndexError,
        MemoryError,
    ) as err:
        raise InputError(f"{path}: {_torch_load_problem(path, err, what)}") from None
    if not isinstance(obj, dict):
        raise InputError(f"{path}: not a posecast {what} (holds a {type(obj).__name__}, not a dict)")
    if format is not None and obj.get("format") != format:
        found = obj.get("format")
        raise InputError(f"{path}: not a posecast {what} (format {found!r}, expected {format!r})")
    return obj


def _torch_load_problem(path: Path, err: BaseException, what: str) -> str:
    """Why ``torch.load`` failed, without the C++ text of torch's zip reader (``inline_container.cc``)."""
    import zipfile  # here: only a failed load reads the archive

    text = str(err)
    if isinstance(err, RuntimeError) and ("inline_container" in text or "PytorchStreamReader" in text):
        if zipfile.is_zipfile(path):
            with zipfile.ZipFile(path) as archive:
                names = archive.namelist()
            if names and all(name.endswith(".npy") for name in names):
                return f"an .npz archive of numpy arrays, not a torch file (a {what} is one)"
            return f"a zip archive, but not a torch file (not a posecast {what})"
        return f"damaged, truncated or not a posecast {what} (no complete torch archive)"
    return f"damaged, truncated or not a posecast {what} ({type(err).__name__}: {_first_line(err)})"


def save_torch_file(path: str | Path, obj: dict) -> Path:
    """``torch.save`` ``obj`` to ``path`` atomically (see :func:`atomic_write_bytes`); :func:`load_torch_file`
    reads it back. The bytes are built in memory first, so a reader never sees half a checkpoint."""
    import io  # here: the torch files alone load torch

    import torch

    buffer = io.BytesIO()
    torch.save(obj, buffer)
    atomic_write_bytes(path, buffer.getvalue())
    return Path(path)


def _first_line(err: BaseException) -> str:
    text = str(err).strip()
    return text.splitlines()[0][:200] if text else type(err).__name__


def npz_problem(err: BaseException) -> str:
    """What ``np.load(..., allow_pickle=False)``'s failure means, in posecast's words (not numpy's pickle hint)."""
    text = str(err)
    if isinstance(err, ValueError) and "Object arrays cannot be loaded" in text:
        return "it holds pickled Python objects, which posecast never loads (save plain number arrays)"
    if isinstance(err, ValueError) and "pickled" in text:  # neither a zip nor an .npy header: numpy guesses pickle
        return "neither a zip of arrays nor an .npy array"
    return _first_line(err)


def _mapped_members(path: Path) -> dict[str, np.ndarray]:
    """The uncompressed numeric arrays of an ``.npz`` (``np.savez``) mapped from the file copy-on-write instead
    of read: hundreds of MB of predictions then cost no copy. Members it cannot map are left to ``np.load``."""
    import struct  # here: only npz archives are read this way
    import zipfile

    fmt = np.lib.format
    headers = {(1, 0): fmt.read_array_header_1_0, (2, 0): fmt.read_array_header_2_0}
    mapped = {}
    with zipfile.ZipFile(path) as archive, open(path, "rb") as f:
        for info in archive.infolist():
            if info.compress_type != zipfile.ZIP_STORED or not info.filename.endswith(".npy"):
                continue
            f.seek(info.header_offset)
            local = f.read(30)  # the member's local header; its name and extra field follow it
            if len(local) < 30 or local[:4] != b"PK\x03\x04":
                continue
            start = info.header_offset + 30 + sum(struct.unpack("<HH", local[26:30]))
            f.seek(start)
            try:
                shape, fortran, dtype = headers[fmt.read_magic(f)](f)
            except (KeyError, ValueError):
                continue
            nbytes = dtype.itemsize * int(np.prod(shape))
            if dtype.hasobject or dtype.kind not in "biuf" or nbytes == 0 or f.tell() + nbytes > start + info.file_size:
                continue
            order = "F" if fortran else "C"
            member = np.memmap(path, dtype=dtype, mode="c", offset=f.tell(), shape=shape, order=order)
            _check_crc(f, path, info, start)  # what reading the member through zipfile would have checked
            mapped[info.filename[:-4]] = member.view(np.ndarray)  # a plain array; its base keeps the map
    return mapped


def _check_crc(f, path: Path, info, start: int) -> None:
    """A stored member's bytes (from ``start`` in the open file ``f``) against the CRC-32 the archive records for
    them: a member that is mapped rather than read skips zipfile's check, and a flipped byte would be scored as
    a number. Read through a map in 16 MB pieces, never the whole member at once; the pages stay in the cache
    for the arrays that use them (about 1 GB/s: 0.1 s for 100 MB)."""
    import mmap
    import zlib

    crc, piece, end = 0, 1 << 24, start + info.file_size
    with mmap.mmap(f.fileno(), 0, access=mmap.ACCESS_READ) as view:
        for at in range(start, end, piece):
            crc = zlib.crc32(view[at : min(at + piece, end)], crc)
    if crc != info.CRC:
        raise InputError(
            f"{path}: damaged: member {info.filename!r} fails its CRC-32 check (its bytes are not the ones "
            "written); nothing of it is used"
        )


def load_npz(path: str | Path) -> dict[str, np.ndarray]:
    """All arrays of an ``.npz`` file; a missing or unreadable file is an :class:`InputError`."""
    path = Path(path)
    if path.is_dir():
        raise InputError(f"{path}: a folder, not an .npz file")
    if not path.is_file():
        raise InputError(f"{path}: no such file")
    try:
        with np.load(path, allow_pickle=False) as data:
            if not hasattr(data, "files"):
                raise InputError(f"{path}: a single .npy array, not an .npz archive")
            mapped = _mapped_members(path)
            return {key: mapped[key] if key in mapped else data[key] for key in data.files}
    except InputError:
        raise
    except Exception as err:  # noqa: BLE001 — BadZipFile, EOFError, OSError, ValueError (object arrays): the file's fault
        raise InputError(f"{path}: not a readable .npz file ({npz_problem(err)})") from None


# --------------------------------------------------------------------------- pickles that may name only some globals


def numpy_pickle_globals() -> dict[tuple[str, str], object]:
    """The globals a pickled ndarray names: its reconstructor, the class, dtypes and scalars (numpy 1 and 2 paths)."""
    try:
        from numpy._core import multiarray  # numpy 2
    except ImportError:  # numpy 1
        from numpy.core import multiarray

    allowed = {("numpy", "ndarray"): np.ndarray, ("numpy", "dtype"): np.dtype}
    for module in ("numpy.core.multiarray", "numpy._core.multiarray"):
        allowed[(module, "_reconstruct")] = multiarray._reconstruct
        allowed[(module, "scalar")] = multiarray.scalar
    return allowed


class RestrictedUnpickler(pickle.Unpickler):
    """An unpickler that builds plain containers, numbers, strings and the globals of ``allowed`` and nothing else.

    A pickle runs code by naming a global (``os.system``, ``builtins.eval``) that loading then calls; here
    any global outside ``allowed`` (``{(module, name): object}``) is an :class:`InputError` naming ``where``,
    raised before anything is called. ``what`` says what the file may hold (``"a numpy array"``).
    """

    def __init__(
        self, file: BinaryIO, *, where: str, allowed: Mapping[tuple[str, str], object], what: str, encoding="ASCII"
    ):
        super().__init__(file, encoding=encoding)
        self._where, self._allowed, self._what = where, allowed, what

    def find_class(self, module: str, name: str):
        found = self._allowed.get((module, name))
        if found is None:
            raise InputError(f"{self._where}: refused to load: the pickle names {module}.{name}, not {self._what}")
        return found

    def persistent_load(self, pid):
        raise InputError(f"{self._where}: refused to load: the pickle refers to outside objects, not {self._what}")


def load_restricted_pickle(
    source: str | Path | bytes,
    *,
    allowed: Mapping[tuple[str, str], object],
    what: str,
    where: str | None = None,
    encoding: str = "ASCII",
):
    """The object of a pickle file (or of ``bytes``, named ``where``) read with :class:`RestrictedUnpickler`;
    a refused global or a damaged pickle is an :class:`InputError` naming the file."""
    if isinstance(source, bytes):
        where, file = where or "pickle", io.BytesIO(source)
    else:
        path = Path(source)
        if path.is_dir():
            raise InputError(f"{path}: a folder, not a file")
        if not path.is_file():
            raise InputError(f"{path}: file not found")
        where, file = where or str(path), None
    try:
        with file if file is not None else open(path, "rb") as f:
            return RestrictedUnpickler(f, where=where, allowed=allowed, what=what, encoding=encoding).load()
    except InputError:
        raise
    except Exception as err:  # noqa: BLE001 — UnpicklingError, EOFError, ValueError, TypeError of a damaged file
        raise InputError(f"{where}: cannot read pickle: {type(err).__name__}: {_first_line(err)}") from None


def load_numpy_pickle(source: str | Path | bytes, *, where: str | None = None, encoding: str = "latin1"):
    """A pickle of numpy arrays in plain containers (3DPW's files; Python 2's ``str`` decoded as latin-1,
    which keeps every byte): :func:`load_restricted_pickle` allowing :func:`numpy_pickle_globals` only."""
    return load_restricted_pickle(
        source, allowed=numpy_pickle_globals(), what="a numpy array", where=where, encoding=encoding
    )


def load_npz_pickle(path: str | Path, key: str):
    """The object array ``key`` of an ``.npz`` whose ``.npy`` member holds a pickle (``np.savez`` of Python
    objects), unpickled by :func:`load_numpy_pickle`: numpy arrays in dicts, lists, strings and numbers only.

    Returns the object ndarray (a 0-d one for a saved dict: ``.item()`` is the dict). A missing file, a file
    that is no zip, no member ``key``, or a member of plain numbers, is an :class:`InputError` naming the file.
    """
    import zipfile

    path = Path(path)
    if path.is_dir():
        raise InputError(f"{path}: a folder, not an .npz file")
    if not path.is_file():
        raise InputError(f"{path}: file not found")
    fmt = np.lib.format
    headers = {(1, 0): fmt.read_array_header_1_0, (2, 0): fmt.read_array_header_2_0}
    try:
        with zipfile.ZipFile(path) as archive:
            names = archive.namelist()
            if f"{key}.npy" not in names:
                members = sorted(n.removesuffix(".npy") for n in names)
                raise InputError(f"{path}: no array {key!r} in the archive (has {members})")
            with archive.open(f"{key}.npy") as member:
                version = fmt.read_magic(member)
                if version not in headers:
                    raise InputError(f"{path}: {key!r} is an .npy array of unknown version {version}")
                shape, _, dtype = headers[version](member)
                if not dtype.hasobject:
                    raise InputError(f"{path}: {key!r} holds a {dtype} array of shape {shape}, not pickled objects")
                payload = member.read()
    except InputError:
        raise
    except Exception as err:  # noqa: BLE001 — BadZipFile, a damaged member (zlib.error, EOFError), ValueError
        raise InputError(f"{path}: not a readable .npz archive ({type(err).__name__}: {_first_line(err)})") from None
    found = load_numpy_pickle(payload, where=str(path), encoding="ASCII")
    if not isinstance(found, np.ndarray):
        raise InputError(f"{path}: {key!r} does not hold an object array (it unpickles to a {type(found).__name__})")
    return found
