"""Atomic file writes: write a temporary file beside the target, then rename it into place.

A reader never sees a half-written file, and an interrupted write leaves the old file.
The file gets the permissions a plain ``open()`` would give a new file: ``0o666`` less the
umask (``0o644`` under the usual umask ``022``), not ``mkstemp``'s private ``0o600``.
"""

from __future__ import annotations

import contextlib
import errno
import os
import tempfile
from pathlib import Path
from typing import IO, Iterator


class WriteError(OSError):
    """A file could not be written (disk full, no permission, …); ``filename`` is the target."""


def temporary_names(path: str | Path) -> str:
    """The glob pattern of the temporary files :func:`atomic_write` makes for ``path`` (a
    process killed mid-write leaves one)."""
    return f".{Path(path).name}.*.tmp"


@contextlib.contextmanager
def atomic_write(path: str | Path, mode: str = "w", **kwargs) -> Iterator[IO]:
    """Open a temporary file for writing; on success it replaces ``path`` atomically.

    A symbolic link is followed: the file it points to is replaced, not the link. A path that
    exists but is no regular file (a directory, a device such as ``/dev/full``) is refused,
    since the rename would replace it. An OSError while writing becomes a
    :class:`WriteError` naming ``path``.
    """
    path = Path(path)                                 # named in errors, as the user gave it
    target = Path(os.path.realpath(path))
    if target.exists() and not target.is_file():
        raise WriteError(errno.EEXIST, "exists and is not a regular file", str(path))
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent)
    except OSError as err:
        raise _write_error(err, path) from err
    try:
        os.fchmod(fd, _new_file_mode())
        with os.fdopen(fd, mode, **kwargs) as f:
            yield f
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, target)
    except BaseException as err:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        if isinstance(err, OSError) and not isinstance(err, WriteError):
            raise _write_error(err, path) from err
        raise


def _write_error(err: OSError, path: Path) -> WriteError:
    """``err`` as a :class:`WriteError` that names the file being written."""
    return WriteError(err.errno, err.strerror or str(err), str(path))


def _new_file_mode() -> int:
    """``0o666`` less the process umask: the mode ``open()`` gives a new file."""
    mask = os.umask(0o077)   # read the umask; a file created meanwhile is only more private
    os.umask(mask)
    return 0o666 & ~mask


def atomic_write_text(path: str | Path, text: str) -> None:
    """Write ``text`` to ``path`` atomically (UTF-8)."""
    with atomic_write(path, "w", encoding="utf-8") as f:
        f.write(text)
