"""Atomic file writes, and the lock of an output folder: no completed work is lost.

A reader sees the old file or the new one, never a part of one: every results file turbo
writes (checkpoints, episode logs, BO state, evaluation logs, tables, figures, reports) goes
through `write_atomic`, which writes a temporary file ``.<name>.<random>.tmp`` beside the
target, flushes and fsyncs it, moves it onto the target with `os.replace` and fsyncs the
folder. A kill mid-write leaves at most such a temporary file; `output_folder`, which every
command that writes into a results folder holds, takes the folder's lock and removes them.

>>> import pathlib, tempfile
>>> from turbo.atomic_io import output_folder, write_text_atomic
>>> out = pathlib.Path(tempfile.mkdtemp())
>>> with output_folder(out):
...     write_text_atomic(out / "state.json", '{"ys": [1.0]}')
>>> (out / "state.json").read_text()
'{"ys": [1.0]}'
"""

from __future__ import annotations

import contextlib
import fcntl
import os
import pathlib
import re
import tempfile
import threading
import warnings
from collections.abc import Callable, Iterator
from typing import TYPE_CHECKING, BinaryIO

from turbo.errors import OutputLockedError, StaleLockWarning, TurboFileError

if TYPE_CHECKING:
    import polars as pl

__all__ = [
    "LOCK_NAME",
    "lock_output",
    "output_folder",
    "remove_stale_temp_files",
    "write_atomic",
    "write_parquet_atomic",
    "write_path_atomic",
    "write_text_atomic",
]

#: The lock file of an output folder; it holds the pid of the process that has the lock.
LOCK_NAME = ".turbo.lock"
# `tempfile.mkstemp` names: the prefix, 8 characters of [a-z0-9_], the suffix.
_TEMP = re.compile(r"^\..+\.[a-z0-9_]{8}\.tmp$")
# The process's umask, read once (reading it means setting it).
_UMASK = os.umask(0o022)
os.umask(_UMASK)


def _fsync_dir(folder: pathlib.Path) -> None:
    fd = os.open(folder, os.O_RDONLY | os.O_DIRECTORY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


@contextlib.contextmanager
def _temp_beside(target: pathlib.Path) -> Iterator[tuple[int, pathlib.Path]]:
    """A temporary file beside ``target`` (fd and path), moved onto it on success and removed
    on any error; the folder is fsynced after the move."""
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent)
    try:
        os.fchmod(fd, 0o666 & ~_UMASK)  # mkstemp's 0600 would make results private
        yield fd, pathlib.Path(tmp)
        os.replace(tmp, target)
    except BaseException:
        pathlib.Path(tmp).unlink(missing_ok=True)
        raise
    _fsync_dir(target.parent)


@contextlib.contextmanager
def _named_os_errors(path: str | os.PathLike[str]) -> Iterator[None]:
    """An OSError of a write (a full disk, a read-only folder) as a `TurboFileError` naming
    ``path``: what the CLI reports as an error, not a traceback."""
    try:
        yield
    except TurboFileError:
        raise
    except OSError as e:
        raise TurboFileError(f"{path}: cannot write it ({e.strerror or e})") from e


def write_atomic(path: str | os.PathLike[str], write: Callable[[BinaryIO], object]) -> None:
    """Calls ``write`` on a temporary file beside ``path``, syncs it, then moves it onto ``path``,
    so that readers see the old file or the new one, never a part of one. An OSError becomes a
    `TurboFileError` naming ``path``."""
    with _named_os_errors(path), _temp_beside(pathlib.Path(path)) as (fd, _):
        with os.fdopen(fd, "wb") as f:
            write(f)
            f.flush()
            os.fsync(f.fileno())


def write_path_atomic(path: str | os.PathLike[str], write: Callable[[pathlib.Path], object]) -> None:
    """`write_atomic` for writers that take a path rather than a file (a native ``save``):
    ``write`` writes the temporary path it is given."""
    with _named_os_errors(path), _temp_beside(pathlib.Path(path)) as (fd, tmp):
        os.close(fd)
        write(tmp)
        fd = os.open(tmp, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)


def write_parquet_atomic(frame: pl.DataFrame, path: str | os.PathLike[str]) -> None:
    """Writes ``frame`` to ``path`` with `write_atomic`."""
    write_atomic(path, frame.write_parquet)


def write_text_atomic(path: str | os.PathLike[str], text: str) -> None:
    """Writes ``text`` (UTF-8) to ``path`` with `write_atomic`."""
    write_atomic(path, lambda f: f.write(text.encode()))


def remove_stale_temp_files(folder: str | os.PathLike[str]) -> list[pathlib.Path]:
    """Removes the temporary files that interrupted atomic writes left under ``folder`` (hidden
    subfolders are not searched); returns them. Call it only while holding the folder's lock,
    so that no live writer's file goes."""
    removed = []
    for root, dirs, files in os.walk(folder):
        dirs[:] = [d for d in dirs if not d.startswith(".")]
        for name in files:
            if _TEMP.match(name):
                path = pathlib.Path(root) / name
                path.unlink(missing_ok=True)
                removed.append(path)
    return removed


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def _read_pid(fd: int) -> int | None:
    text = os.pread(fd, 64, 0).decode(errors="replace").strip()
    return int(text) if text.isdigit() else None


_held: dict[pathlib.Path, int] = {}
_held_guard = threading.Lock()


@contextlib.contextmanager
def lock_output(folder: str | os.PathLike[str]) -> Iterator[pathlib.Path]:
    """Holds the lock of output folder ``folder`` (created if missing) while the block runs.

    The lock is `fcntl.flock` on ``folder/.turbo.lock``, which the kernel releases when its
    holder dies; the file holds the holder's pid. A lock left by a process that is gone is
    taken over with a `StaleLockWarning`. Re-entrant within a process.

    Raises:
        OutputLockedError: another live process holds the folder; the message names the
            folder and the holder's pid.
        TurboFileError: the folder or its lock file cannot be created.
    """
    root = pathlib.Path(folder)
    try:
        root.mkdir(parents=True, exist_ok=True)
        key = root.resolve()
        lock_path = root / LOCK_NAME
        with _held_guard:
            nested = key in _held
            if nested:
                _held[key] += 1
        if not nested:
            fd = os.open(lock_path, os.O_RDWR | os.O_CREAT | os.O_CLOEXEC, 0o644)
    except OSError as e:
        raise TurboFileError(f"{folder}: cannot use as an output folder ({e.strerror or e})") from e
    if nested:
        try:
            yield root
        finally:
            with _held_guard:
                _held[key] -= 1
        return
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        holder = _read_pid(fd)
        os.close(fd)
        who = "another process" if holder is None else f"process {holder}"
        if holder is not None and not _pid_alive(holder):
            who += " (gone; a child of it still holds the lock)"
        raise OutputLockedError(
            f"{root}: output folder in use by {who} (lock file {lock_path}); wait for it to "
            "finish, or pass another --out"
        ) from None
    try:
        previous = _read_pid(fd)
        if previous is not None and previous != os.getpid():
            warnings.warn(
                f"{root}: took over the lock of process {previous}, which ended without releasing it",
                StaleLockWarning,
                stacklevel=3,
            )
        try:
            os.ftruncate(fd, 0)
            os.pwrite(fd, f"{os.getpid()}\n".encode(), 0)
            os.fsync(fd)
        except OSError as e:
            raise TurboFileError(
                f"{lock_path}: cannot write the output folder's lock ({e.strerror or e})"
            ) from e
        with _held_guard:
            _held[key] = 1
        try:
            yield root
        finally:
            with _held_guard:
                del _held[key]
            os.ftruncate(fd, 0)
    finally:
        os.close(fd)  # releases the flock


@contextlib.contextmanager
def output_folder(folder: str | os.PathLike[str]) -> Iterator[pathlib.Path]:
    """`lock_output`, then `remove_stale_temp_files` (when this call took the lock, not a
    nested one): what a command holds on its ``--out``."""
    with lock_output(folder) as root:
        with _held_guard:
            fresh = _held.get(root.resolve()) == 1
        if fresh:
            remove_stale_temp_files(root)
        yield root
