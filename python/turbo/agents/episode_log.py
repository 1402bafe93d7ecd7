"""An append-only table of completed episodes that an interrupted run does not lose.

Each `EpisodeLog.append` adds one row and, when the log has a path, rewrites the whole table
to parquet atomically (a temporary file in the same folder, fsync, then `os.replace`), so the
file on disk always holds every completed episode and is never half written. Tables are small
(one row per episode), so rewriting them whole costs nothing next to an episode. A resumed run
reads the file back with `EpisodeLog.resume` and keeps the rows its checkpoint covers.

>>> import polars as pl
>>> from turbo.agents.episode_log import EpisodeLog
>>> log = EpisodeLog(pl.Schema({"episode": pl.Int64, "return": pl.Float64}))
>>> log.append({"episode": 0, "return": -12.5})
>>> log.append({"episode": 1, "return": -9.0})
>>> log.frame()["return"].to_list()
[-12.5, -9.0]
"""

from __future__ import annotations

import os
import pathlib
from collections.abc import Mapping
from typing import Any

import polars as pl

from turbo.atomic_io import write_parquet_atomic
from turbo.errors import ConfigError, TurboFileError

__all__ = ["EpisodeLog"]


class EpisodeLog:
    """Rows of a fixed schema, one per completed episode; flushed to ``path`` after every row.

    Args:
        schema: column names and polars types; every appended row has exactly these keys.
        path: parquet file to keep up to date, or ``None`` to keep the table in memory only.
    """

    def __init__(self, schema: pl.Schema, path: str | os.PathLike[str] | None = None) -> None:
        self.schema = schema
        self.path = pathlib.Path(path) if path is not None else None
        self._columns: dict[str, list[Any]] = {name: [] for name in schema.names()}

    @classmethod
    def resume(
        cls, schema: pl.Schema, path: str | os.PathLike[str], *, keep: int | None = None
    ) -> EpisodeLog:
        """The log stored at ``path`` (empty if there is none), cut to its first ``keep`` rows.

        Raises:
            ConfigError: the file holds other columns or types than ``schema``.
            TurboFileError: the file cannot be read, or holds fewer than ``keep`` rows.
        """
        log = cls(schema, path)
        p = pathlib.Path(path)
        if not p.exists():
            if keep:
                raise TurboFileError(f"{p}: no episode log, but the checkpoint counts {keep} episodes")
            return log
        try:
            frame = pl.read_parquet(p)
        except Exception as e:  # polars raises its own ComputeError/OSError family
            raise TurboFileError(f"{p}: cannot read the episode log ({e})") from e
        if frame.schema != schema:
            raise ConfigError(f"{p}: episode log has columns {dict(frame.schema)}, expected {dict(schema)}")
        if keep is not None:
            if frame.height < keep:
                raise TurboFileError(
                    f"{p}: episode log has {frame.height} rows, the checkpoint counts {keep}"
                )
            frame = frame.head(keep)
        log._columns = {name: frame[name].to_list() for name in schema.names()}
        if keep is not None:
            log.flush()
        return log

    def __len__(self) -> int:
        return len(next(iter(self._columns.values()), []))

    def append(self, row: Mapping[str, Any]) -> None:
        """Adds one episode (``None`` for a missing value) and flushes the file.

        Raises:
            ConfigError: ``row`` lacks a column of the schema or has one it does not know.
        """
        missing = [k for k in self._columns if k not in row]
        extra = [k for k in row if k not in self._columns]
        if missing or extra:
            raise ConfigError(f"episode row: missing columns {missing}, unknown columns {extra}")
        for name, values in self._columns.items():
            values.append(row[name])
        self.flush()

    def frame(self) -> pl.DataFrame:
        """The table so far, with the schema's types."""
        return pl.DataFrame(self._columns, schema=self.schema)

    def flush(self) -> None:
        """Writes the whole table to ``path`` atomically (nothing to do without a path)."""
        if self.path is not None:
            write_parquet_atomic(self.frame(), self.path)
