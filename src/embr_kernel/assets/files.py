"""Reading inputs and writing outputs safely.

An input is read only when it is a regular file no larger than a limit, checked on the open file
before a byte is read: a device (``/dev/zero``) would never end, a FIFO would block forever.

An output is checked before any work (an empty name, a missing or read-only folder, a folder
where a file is wanted), then written to a temporary file beside it and renamed over it when
complete, so a failure (a full disk, an error half-way) leaves the old file or none, never half
of one. Every failure is a :class:`~embr_kernel.core.errors.FileError`: one line with the path and
the reason.
"""

from __future__ import annotations

import os
import stat
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from embr_kernel.core.errors import FileError

#: The largest input read whole (a script, a scene manifest): 64 MiB.
MAX_INPUT_BYTES = 64 * 2**20


def read_bytes(path: str | Path, limit: int = MAX_INPUT_BYTES) -> bytes:
    """The content of ``path``, a regular file of at most ``limit`` bytes; a FileError otherwise."""
    try:
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))  # a FIFO must not block the open
    except OSError as error:
        raise FileError(f"{path}: cannot read: {_reason(error)}") from None
    try:
        check_input(path, limit, os.fstat(fd))
    except FileError:
        os.close(fd)
        raise
    with os.fdopen(fd, "rb") as file:
        data = file.read(limit + 1)
    if len(data) > limit:  # it grew since
        raise FileError(f"{path}: larger than the limit of {limit} bytes")
    return data


def check_input(path: str | Path, limit: int = MAX_INPUT_BYTES, status: os.stat_result | None = None) -> None:
    """Raise a FileError unless ``path`` (or its ``status``) is a regular file of at most ``limit`` bytes."""
    if status is None:
        try:
            status = os.stat(path)
        except OSError as error:
            raise FileError(f"{path}: cannot read: {_reason(error)}") from None
    if stat.S_ISDIR(status.st_mode):
        raise FileError(f"{path}: is a folder, not a file")
    if not stat.S_ISREG(status.st_mode):
        raise FileError(f"{path}: not a regular file (a device, FIFO or socket); only files are read")
    if status.st_size > limit:
        raise FileError(f"{path}: {status.st_size} bytes, larger than the limit of {limit} bytes")


def check_output(path: str | Path, *, folder: bool = False) -> Path:
    """``path`` as a Path if a file (``folder``: a folder, made if its parent exists) can be written
    there; a FileError naming the path and the reason otherwise. Call it before any work."""
    if not str(path).strip():
        raise FileError("an empty output name: give a file name")
    path = Path(path)
    exists = path.exists()
    if folder:
        if exists and not path.is_dir():
            raise FileError(f"{path}: is a file, and a folder is needed here")
        _check_folder(path if exists else path.parent, path)
        return path
    if path.is_dir():
        raise FileError(f"{path}: is a folder; give a file name")
    _check_folder(path.parent, path)
    if exists:
        mode = path.stat().st_mode
        if not stat.S_ISREG(mode):
            raise FileError(f"{path}: not a regular file; outputs are written as files")
        if not mode & 0o222 or not os.access(path, os.W_OK):
            raise FileError(f"{path}: the file is read-only")
    return path


def _check_folder(folder: Path, path: Path) -> None:
    if not folder.is_dir():
        raise FileError(f"{path}: the folder {folder} does not exist")
    if not folder.stat().st_mode & 0o222 or not os.access(folder, os.W_OK | os.X_OK):
        raise FileError(f"{path}: the folder {folder} is read-only")


@contextmanager
def replacing(path: str | Path) -> Iterator[Path]:
    """A temporary path beside ``path`` (with its suffix) for the block to write; renamed over
    ``path`` when the block completes, removed when it fails. An OSError becomes a FileError."""
    path = check_output(path)
    try:
        fd, name = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=f".partial{path.suffix}")
    except OSError as error:
        raise FileError(f"{path}: cannot write: {_reason(error)}") from None
    os.close(fd)
    temporary = Path(name)
    try:
        yield temporary
        os.chmod(temporary, _file_mode())
        os.replace(temporary, path)
    except OSError as error:
        raise FileError(f"{path}: cannot write: {_reason(error)}") from None
    finally:
        temporary.unlink(missing_ok=True)


def write_bytes(path: str | Path, data: bytes) -> None:
    """Write ``data`` to ``path`` whole, or not at all."""
    with replacing(path) as temporary:
        temporary.write_bytes(data)


def write_text(path: str | Path, text: str) -> None:
    """Write ``text`` (UTF-8) to ``path`` whole, or not at all."""
    write_bytes(path, text.encode("utf-8"))


def _file_mode() -> int:
    """The mode a new file gets under the process's umask (mkstemp's temporary is 0600)."""
    mask = os.umask(0o022)
    os.umask(mask)
    return 0o666 & ~mask


def _reason(error: OSError) -> str:
    return error.strerror or str(error)
