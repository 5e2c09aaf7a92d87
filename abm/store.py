"""The DuckDB store: tables from sql/schema.sql, one transaction per run, one writer.

DuckDB holds an exclusive lock on a database file opened for writing, so a second sweep
pointed at the same file fails at once with ``StoreBusyError`` instead of corrupting it. A run
is written in bulk (Arrow tables) inside one transaction: after a crash or a kill the
file holds every finished run whole and no partial one.
"""

from __future__ import annotations

import contextlib
import functools
import re
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import duckdb
import pandas as pd
import pyarrow as pa

SQL_DIR = Path(__file__).resolve().parent.parent / "sql"
SCHEMA_PATH = SQL_DIR / "schema.sql"


class StoreBusyError(RuntimeError):
    """The database file is held by another process."""


class StoreError(RuntimeError):
    """The database file cannot be opened or read as asked."""


def schema_sql() -> str:
    return SCHEMA_PATH.read_text()


@functools.cache
def schema_columns() -> dict[str, list[tuple[str, str]]]:
    """Table -> [(column, type)] as sql/schema.sql defines them."""
    con = duckdb.connect()
    con.execute(schema_sql())
    tables = [r[0] for r in con.execute("SELECT table_name FROM duckdb_tables()").fetchall()]
    out = {}
    for table in tables:
        rows = con.execute(
            "SELECT column_name, data_type FROM duckdb_columns() WHERE table_name = ? "
            "ORDER BY column_index",
            [table],
        ).fetchall()
        out[table] = [(c, t) for c, t in rows]
    con.close()
    return out


class Store:
    """A DuckDB file with the project's schema."""

    def __init__(self, path: str | Path, read_only: bool = False) -> None:
        self.path = Path(path)
        if read_only and not self.path.exists():
            raise StoreError(f"{self.path}: no such database")
        if not read_only:
            self.path.parent.mkdir(parents=True, exist_ok=True)
        self.con = self._connect(read_only)
        if not read_only:
            self._add_missing_columns()
        elif self._missing_columns():
            # a file written by an older version: bring it up to date once, then read
            self.con.close()
            self.con = self._connect(False)
            self._add_missing_columns()
            self.con.close()
            self.con = self._connect(True)

    def _connect(self, read_only: bool) -> duckdb.DuckDBPyConnection:
        try:
            con = duckdb.connect(str(self.path), read_only=read_only)
        except duckdb.IOException as exc:
            text = str(exc)
            if "lock" in text.lower():
                pid = re.search(r"PID (\d+)", text)
                who = f" (process {pid.group(1)})" if pid else ""
                raise StoreBusyError(
                    f"{self.path}: the database is in use by another process{who}; "
                    "wait for it to finish or use another --db"
                ) from None
            raise StoreError(f"{self.path}: cannot open the database: {text}") from None
        # no progress bar in the middle of output (in Jupyter DuckDB refuses to change the
        # setting without ipywidgets: its default is kept there)
        with contextlib.suppress(duckdb.Error):
            con.execute("SET enable_progress_bar = false")
        return con

    def _missing_columns(self) -> list[tuple[str, str, str]]:
        """(table, column, type) of the schema that the file lacks."""
        have: dict[str, set[str]] = {}
        for table, column in self.con.execute(
                "SELECT table_name, column_name FROM duckdb_columns()").fetchall():
            have.setdefault(table, set()).add(column)
        return [(table, name, dtype) for table, columns in schema_columns().items()
                if table in have for name, dtype in columns if name not in have[table]]

    def _add_missing_columns(self) -> None:
        """Bring an older file up to the current schema (columns are only ever added)."""
        self.con.execute(schema_sql())  # tables added since
        for table, name, dtype in self._missing_columns():
            self.con.execute(f'ALTER TABLE {table} ADD COLUMN "{name}" {dtype}')

    def close(self) -> None:
        self.con.close()

    def __enter__(self) -> Store:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    # ------------------------------------------------------------------ writing
    def finished_run_ids(self) -> set[str]:
        rows = self.con.execute("SELECT run_id FROM runs WHERE status = 'ok'").fetchall()
        return {r[0] for r in rows}

    def write_run(self, tables: Mapping[str, pa.Table]) -> None:
        """Write one run's tables in one transaction (replacing a failed earlier attempt)."""
        run_ids = tables["runs"].column("run_id").to_pylist()
        con = self.con
        con.begin()
        try:
            earlier = con.execute(
                "SELECT count(*) FROM runs WHERE run_id IN (SELECT unnest(?))", [run_ids]
            ).fetchall()[0][0]
            if earlier:
                for table in self._run_tables():
                    con.execute(f"DELETE FROM {table} WHERE run_id IN (SELECT unnest(?))",
                                [run_ids])
            for name, table in tables.items():
                con.register("_incoming", table)
                con.execute(f"INSERT INTO {name} BY NAME SELECT * FROM _incoming")
                con.unregister("_incoming")
            con.commit()
        except BaseException:
            con.rollback()
            raise

    def stale_run_ids(self, experiments: set[str], current: set[str],
                      code_version: str) -> list[str]:
        """Runs of these experiments that the current configurations no longer produce, or
        that another version of the engine made."""
        rows = self.con.execute(
            "SELECT run_id, code_version FROM runs WHERE experiment IN (SELECT unnest(?))",
            [sorted(experiments)],
        ).fetchall()
        return sorted(r for r, code in rows if r not in current or code != code_version)

    def delete_runs(self, run_ids: list[str]) -> None:
        """Remove runs from every table, in one transaction."""
        con = self.con
        con.begin()
        try:
            for table in self._run_tables():
                con.execute(f"DELETE FROM {table} WHERE run_id IN (SELECT unnest(?))",
                            [run_ids])
            con.commit()
        except BaseException:
            con.rollback()
            raise

    def _run_tables(self) -> list[str]:
        return [r[0] for r in self.con.execute(
            "SELECT table_name FROM duckdb_columns() WHERE column_name = 'run_id'"
        ).fetchall()]

    # ------------------------------------------------------------------ reading
    def query(self, sql: str, params: Mapping[str, Any] | list | None = None) -> pd.DataFrame:
        return self.con.execute(sql, params or []).df()


def read_sql_file(name: str) -> str:
    """A query of the project's sql/ folder, by file name."""
    path = Path(name)
    if not path.is_file():
        path = SQL_DIR / name
    if not path.is_file():
        raise StoreError(f"{name}: no such SQL file (looked in the working folder and {SQL_DIR})")
    return path.read_text()
