"""Atomic file writes: write to a temporary file beside the target, then rename.

A reader never sees a half-written file, and an interrupted write leaves the old one intact.
A file the project ships (any file in ``lettersim.data_dir()``, or one tracked by git) is replaced
only when asked: ``refuse_shipped`` says which file and the flag that allows it, and inside
``keep_shipped()`` (every command of the command line) ``atomic_write`` refuses such a file too.
"""

from __future__ import annotations

import contextvars
import errno
import os
import subprocess
import tempfile
from collections.abc import Callable, Iterable, Iterator
from contextlib import contextmanager
from pathlib import Path

from lettersim.paths import DataNotFound, data_dir

__all__ = [
    "NotWritableError",
    "ShippedFileError",
    "atomic_write",
    "atomic_write_text",
    "keep_shipped",
    "refuse_shipped",
    "shipped",
    "writable_dir",
]

OVERWRITE_FLAG = "--overwrite"
_KEEP = contextvars.ContextVar("lettersim_keep_shipped", default=False)  # set by keep_shipped()


class ShippedFileError(ValueError):
    """A write would replace a file the project ships; the message names it and the flag that allows it."""


def _tracked(path: Path) -> bool:
    """Whether git tracks ``path`` (False without git or outside a repository)."""
    try:
        done = subprocess.run(
            ["git", "-C", str(path.parent), "ls-files", "--error-unmatch", "--", path.name],
            capture_output=True,
            timeout=10,
        )
    except (OSError, subprocess.SubprocessError):
        return False
    return done.returncode == 0


def shipped(path: str | Path) -> str | None:
    """Why ``path`` is the project's: "is shipped data in DIR" or "is tracked by git"; None for a
    file that may be written (a new one, or one made here and not committed)."""
    path = Path(path)
    if not path.is_file():
        return None
    resolved = path.resolve()
    try:
        data = data_dir()
    except DataNotFound:
        data = None
    if data is not None and resolved.is_relative_to(data.resolve()):
        return f"is shipped data in {data}"
    if _tracked(resolved):
        return "is tracked by git"
    return None


def refuse_shipped(paths: Iterable[str | Path], overwrite: bool | None = None) -> None:
    """Raise ``ShippedFileError`` naming the first of ``paths`` that is shipped, unless ``overwrite``
    (None: as ``keep_shipped`` says, so that a library function may check the files it plans to write).

    Call it before any work with the files a command will replace, so it fails in a second.
    """
    if overwrite is None:
        overwrite = not _KEEP.get()
    if overwrite:
        return
    for path in paths:
        why = shipped(path)
        if why is not None:
            raise ShippedFileError(f"{path} {why}; give {OVERWRITE_FLAG} to replace it")


@contextmanager
def keep_shipped(keep: bool = True) -> Iterator[None]:
    """Inside it (``keep=True``) ``atomic_write`` refuses to replace a shipped file (``refuse_shipped``)."""
    token = _KEEP.set(keep)
    try:
        yield
    finally:
        _KEEP.reset(token)


def _not_writable(err: OSError, path: Path) -> NotWritableError:
    """``err`` naming ``path``; mkdir's "File exists" for a folder that is a file says what it means."""
    if isinstance(err, FileExistsError):
        return NotWritableError(errno.ENOTDIR, f"Not a directory ({err.filename} is a file)", str(path))
    return NotWritableError(err.errno, err.strerror or str(err), str(path))


def atomic_write(path: str | Path, write: Callable[[str], None], suffix: str = ".tmp") -> Path:
    """Call ``write(tmp_path)`` then rename the result onto ``path`` (mode 0644). Returns ``path``.

    Inside ``keep_shipped()`` a shipped ``path`` raises ``ShippedFileError`` first.
    An ``OSError`` on the way (the folder cannot be made or written, the disk is full) comes out
    as ``NotWritableError`` naming ``path``.

    ``suffix`` lets writers that infer the format from the name (matplotlib) see the right one.
    """
    path = Path(path)
    refuse_shipped([path])
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=suffix)
    except OSError as err:
        raise _not_writable(err, path) from err
    os.close(fd)
    try:
        write(tmp)
        os.chmod(tmp, 0o644)  # mkstemp makes it private; our files are for reading
        os.replace(tmp, path)
    except BaseException as err:
        Path(tmp).unlink(missing_ok=True)
        if isinstance(err, OSError) and not isinstance(err, NotWritableError):  # disk full, quota, ...
            raise NotWritableError(err.errno, err.strerror or str(err), str(path)) from err
        raise
    return path


def atomic_write_text(path: str | Path, text: str) -> Path:
    """Write ``text`` to ``path`` atomically."""
    return atomic_write(path, lambda tmp: Path(tmp).write_text(text))


class NotWritableError(OSError):
    """A file or folder that cannot be created or written; ``filename`` names it, ``strerror`` says why."""


def writable_dir(path: str | Path) -> Path:
    """Create the folder ``path`` if missing and prove it writable by writing and removing a probe file.

    Call it before long work whose results go there, so that a read-only or impossible folder
    fails in a second, not after an hour of simulation. Raises ``NotWritableError`` naming
    ``path`` (its ``strerror``: Permission denied, Not a directory, Read-only file system, ...).
    Checking the mode bits would not do: root may write where they say no, a read-only mount
    refuses whatever they say.
    """
    path = Path(path)
    try:
        path.mkdir(parents=True, exist_ok=True)
        fd, probe = tempfile.mkstemp(dir=path, prefix=".write-probe.", suffix=".tmp")
        os.close(fd)
        os.unlink(probe)
    except OSError as err:
        raise _not_writable(err, path) from err
    return path
