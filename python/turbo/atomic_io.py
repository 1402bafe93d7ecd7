"""Atomic file writes: a reader sees the old file or the new one, never a part of one.

Every results file turbo writes (checkpoints, episode logs, BO state, evaluation logs) goes
through `write_atomic`, so that a run interrupted at any point loses no completed work.

>>> import pathlib, tempfile
>>> from turbo.atomic_io import write_text_atomic
>>> path = pathlib.Path(tempfile.mkdtemp()) / "state.json"
>>> write_text_atomic(path, '{"ys": [1.0]}')
>>> path.read_text()
'{"ys": [1.0]}'
"""

from __future__ import annotations

import os
import pathlib
import tempfile
from collections.abc import Callable
from typing import BinaryIO

import polars as pl

__all__ = ["write_atomic", "write_parquet_atomic", "write_text_atomic"]


def write_atomic(path: str | os.PathLike[str], write: Callable[[BinaryIO], object]) -> None:
    """Calls ``write`` on a temporary file beside ``path``, syncs it, then moves it onto ``path``,
    so that readers see the old file or the new one, never a part of one."""
    target = pathlib.Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent)
    try:
        with os.fdopen(fd, "wb") as f:
            write(f)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, target)
    except BaseException:
        pathlib.Path(tmp).unlink(missing_ok=True)
        raise


def write_parquet_atomic(frame: pl.DataFrame, path: str | os.PathLike[str]) -> None:
    """Writes ``frame`` to ``path`` with `write_atomic`."""
    write_atomic(path, frame.write_parquet)


def write_text_atomic(path: str | os.PathLike[str], text: str) -> None:
    """Writes ``text`` (UTF-8) to ``path`` with `write_atomic`."""
    write_atomic(path, lambda f: f.write(text.encode()))
