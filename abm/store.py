"""The DuckDB store: tables from sql/schema.sql, each run in one transaction, one writer.

Only files that identify as this project's databases are ever changed: a file records its
schema version in the ``abm_schema`` table; a file without it whose ``runs`` table has the
project's identity columns is a legacy project file, migrated (in one transaction) the
first time it is opened for writing. Any other DuckDB file is refused.

DuckDB lets one process hold a file for writing and nobody else read it meanwhile, so
connections are short-lived: a sweep's writer opens the file, writes the finished runs
(each in its own transaction) and closes it again; a read-only ``Store`` opens the file
for one query or one ``with`` block. Both retry for a bounded time when the other side
holds the file. A run is written in bulk (Arrow tables) inside one transaction: after a
crash or a kill the file holds every finished run whole and no partial one.
"""

from __future__ import annotations

import contextlib
import functools
import importlib.resources
import os
import re
import signal
import threading
import time
from collections.abc import Iterator, Mapping, Sequence
from datetime import UTC, datetime
from importlib.resources.abc import Traversable
from pathlib import Path
from typing import Any

import duckdb
import pandas as pd
import pyarrow as pa

from abm import __version__

SCHEMA_VERSION = 2  # 1: the files written before abm_schema existed (legacy)
IDENTITY_COLUMNS = ("run_id", "experiment", "seed", "status", "config_json")
META_SQL = """
CREATE TABLE IF NOT EXISTS abm_schema (
    version INTEGER NOT NULL,       -- the schema version of this file (abm.store.SCHEMA_VERSION)
    created_by VARCHAR NOT NULL,    -- program and version that created or migrated the file
    created_at TIMESTAMP NOT NULL,
    migrated_at TIMESTAMP
);
CREATE TABLE IF NOT EXISTS sweep_progress (
    sweep_id VARCHAR PRIMARY KEY,   -- one row per invocation of a sweep
    label VARCHAR,                  -- the experiment(s) it runs
    total INTEGER NOT NULL,         -- runs of the invocation
    skipped INTEGER NOT NULL,       -- already in the database when it started
    done INTEGER NOT NULL,          -- written by it so far (status ok)
    failed INTEGER NOT NULL,        -- written by it so far (status failed)
    status VARCHAR NOT NULL,        -- running | done | interrupted
    pid INTEGER,
    host VARCHAR,
    started_at TIMESTAMP NOT NULL,
    updated_at TIMESTAMP NOT NULL
);
"""


def _batches(runs: Sequence[Mapping[str, pa.Table]]
             ) -> Iterator[tuple[Mapping[str, pa.Table], list[str]]]:
    """Runs' tables joined table by table (one insert each), with their run ids; the runs
    one by one where their columns cannot be joined (``INSERT .. BY NAME`` takes each)."""
    run_ids = [rid for tables in runs for rid in tables["runs"].column("run_id").to_pylist()]
    if len(runs) > 1:
        names: dict[str, list[pa.Table]] = {}
        for tables in runs:
            for name, table in tables.items():
                names.setdefault(name, []).append(table)
        try:
            joined = {name: pa.concat_tables(tables, promote_options="permissive")
                      for name, tables in names.items()}
        except (pa.ArrowInvalid, pa.ArrowTypeError, pa.ArrowNotImplementedError):
            joined = None
        if joined is not None:
            yield joined, run_ids
            return
    for tables in runs:
        yield tables, tables["runs"].column("run_id").to_pylist()


def busy_wait_s() -> float:
    """How long a connection waits for a file another process holds (ABM_BUSY_WAIT_S)."""
    try:
        return max(0.0, float(os.environ.get("ABM_BUSY_WAIT_S", "30")))
    except ValueError:
        return 30.0


def sql_files() -> Traversable:
    """The project's packaged queries (``sql/`` in the repository, ``abm.sql`` installed)."""
    return importlib.resources.files("abm.sql")


class StoreBusyError(RuntimeError):
    """The database file is held by another process."""


class StoreError(RuntimeError):
    """The database file cannot be opened or read as asked."""


def schema_sql() -> str:
    return (sql_files() / "schema.sql").read_text()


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


def _now() -> datetime:
    return datetime.now(UTC).replace(tzinfo=None)


# ---------------------------------------------------------------------------------------
# signals: a transaction being written is never interrupted
# ---------------------------------------------------------------------------------------
_DEFERRING: list[bool] = []


@contextlib.contextmanager
def deferred_signals() -> Iterator[None]:
    """Hold SIGINT and SIGTERM back while the block runs (a commit), then act on them:
    KeyboardInterrupt after the block. Only in the main thread (elsewhere a no-op)."""
    if threading.current_thread() is not threading.main_thread() or _DEFERRING:
        yield  # not ours to handle, or an enclosing block already defers them
        return
    caught: list[int] = []

    def hold(signum, _frame):
        caught.append(signum)

    previous = {s: signal.signal(s, hold) for s in (signal.SIGINT, signal.SIGTERM)}
    _DEFERRING.append(True)
    try:
        yield
    finally:
        _DEFERRING.pop()
        for s, handler in previous.items():
            signal.signal(s, handler)
    if caught:
        raise KeyboardInterrupt


# ---------------------------------------------------------------------------------------
# connections
# ---------------------------------------------------------------------------------------
def _holder(text: str) -> str:
    pid = re.search(r"PID (\d+)", text)
    return f" (process {pid.group(1)})" if pid else ""


def _is_lock_error(exc: BaseException) -> bool:
    return isinstance(exc, duckdb.IOException) and "lock" in str(exc).lower()


ATTACHED = "abm_file"  # the name of a file attached to a host connection


def host_connection() -> duckdb.DuckDBPyConnection:
    """An in-memory connection to attach files to: attaching and detaching a file costs a
    few milliseconds, opening and closing a connection tens (a sweep's writer attaches
    its file for each commit and detaches it to let readers in)."""
    con = duckdb.connect()
    with contextlib.suppress(duckdb.Error):
        con.execute("SET enable_progress_bar = false")
    # one thread: a sweep's workers have the cores, and inserts of a few runs gain nothing
    # from DuckDB's parallelism (two threads cost a quarter more CPU for the same writes)
    con.execute("SET threads = 1")
    return con


def release_request(path: Path) -> Path:
    """The file whose modification time asks a sweep writing ``path`` to let it go: the
    sweep's lock file (abm.sweep.SweepLock), which exists while a sweep runs."""
    return path.with_name(path.name + ".lock")


def ask_for_release(path: Path) -> None:
    """Touch the lock file of a sweep holding ``path``, if there is one (nothing else: a
    file held by another program, or a lock file this user may not touch, is waited for)."""
    with contextlib.suppress(OSError):
        os.utime(release_request(path))


def connect(path: Path, read_only: bool, wait_s: float | None = None,
            host: duckdb.DuckDBPyConnection | None = None) -> duckdb.DuckDBPyConnection:
    """Open the file (or, with ``host``, attach it to that connection and make it the
    current database), retrying with backoff for up to ``wait_s`` seconds while another
    process holds it; then ``StoreBusyError`` (one line)."""
    wait_s = busy_wait_s() if wait_s is None else wait_s
    deadline = time.monotonic() + wait_s
    delay = 0.02
    while True:
        try:
            if host is not None:
                quoted = str(path).replace("'", "''")
                mode = " (READ_ONLY)" if read_only else ""
                host.execute(f"ATTACH '{quoted}' AS {ATTACHED}{mode}")
                host.execute(f"USE {ATTACHED}")
                return host
            con = duckdb.connect(str(path), read_only=read_only)
            break
        except duckdb.Error as exc:
            text = str(exc)
            if not _is_lock_error(exc):
                first = text.splitlines()[0] if text else type(exc).__name__
                raise StoreError(f"{path}: cannot open the database: {first}") from None
            ask_for_release(path)  # a sweep keeping the file between commits lets it go
            left = deadline - time.monotonic()
            if left <= 0:
                waited = f" after waiting {wait_s:g} s" if wait_s > 0 else ""
                raise StoreBusyError(
                    f"{path}: the database is in use by another process{_holder(text)}"
                    f"{waited}; try again later, or wait for it to finish, or use another --db"
                ) from None
            time.sleep(min(delay, left))
            delay = min(delay * 2, 0.5)
    # no progress bar in the middle of output (in Jupyter DuckDB refuses to change the
    # setting without ipywidgets: its default is kept there)
    with contextlib.suppress(duckdb.Error):
        con.execute("SET enable_progress_bar = false")
    return con


def _columns(con: duckdb.DuckDBPyConnection) -> dict[str, set[str]]:
    have: dict[str, set[str]] = {}
    for table, column in con.execute(
            "SELECT table_name, column_name FROM duckdb_columns() "
            "WHERE database_name = current_database() AND schema_name = 'main'").fetchall():
        have.setdefault(table, set()).add(column)
    return have


def identify(con: duckdb.DuckDBPyConnection, path: Path) -> int:
    """The schema version of an open file: 0 for an empty file, 1 for a legacy project file,
    else the version ``abm_schema`` records. ``StoreError`` for a file of another program."""
    have = _columns(con)
    if "abm_schema" in have:
        row = con.execute("SELECT max(version) FROM abm_schema").fetchone()
        if row is None or row[0] is None:
            raise StoreError(f"{path}: its abm_schema table is empty; refusing to use it")
        return int(row[0])
    if not have:
        return 0
    if "runs" in have and set(IDENTITY_COLUMNS) <= have["runs"]:
        return 1
    raise StoreError(
        f"{path}: not a database of this project (no abm_schema table, and no runs table with "
        f"the columns {', '.join(IDENTITY_COLUMNS)}); refusing to use it")


def _missing_columns(have: dict[str, set[str]]) -> list[tuple[str, str, str]]:
    """(table, column, type) of the schema that the file's existing tables lack."""
    return [(table, name, dtype) for table, columns in schema_columns().items()
            if table in have for name, dtype in columns if name not in have[table]]


def prepare_for_writing(con: duckdb.DuckDBPyConnection, path: Path) -> None:
    """Create the schema in an empty file or bring a project file of an older schema up to
    date, in one transaction (columns and tables are only ever added)."""
    version = identify(con, path)
    if version > SCHEMA_VERSION:
        raise StoreError(f"{path}: written by a newer version of abm (schema {version}, this "
                         f"one knows {SCHEMA_VERSION}); refusing to change it")
    have = _columns(con)
    missing = _missing_columns(have)
    if (version == SCHEMA_VERSION and not missing and set(schema_columns()) <= set(have)
            and "sweep_progress" in have):
        return
    def body() -> None:
        con.execute(schema_sql())  # tables added since
        con.execute(META_SQL)
        for table, name, dtype in missing:
            con.execute(f'ALTER TABLE {table} ADD COLUMN "{name}" {dtype}')
        if version == 0 or version == 1 and not con.execute(
                "SELECT count(*) FROM abm_schema").fetchone()[0]:
            con.execute("INSERT INTO abm_schema VALUES (?, ?, ?, ?)",
                        [SCHEMA_VERSION, f"abm {__version__}", _now(),
                         _now() if version else None])
        else:
            con.execute("UPDATE abm_schema SET version = ?, migrated_at = ?",
                        [SCHEMA_VERSION, _now()])

    try:
        with deferred_signals():
            Store._transaction(con, body)
    except duckdb.Error as exc:
        raise StoreError(f"{path}: cannot bring the database up to date, left unchanged: "
                         f"{str(exc).splitlines()[0]}") from None


# ---------------------------------------------------------------------------------------
class Store:
    """A DuckDB file with the project's schema.

    Writable (``read_only=False``): opened at once (created, or migrated when it is a
    project file of an older schema) and held until ``close``. Read-only: never written
    to, never migrated; the file is opened for each query, or once for a ``with`` block.
    """

    def __init__(self, path: str | Path, read_only: bool = False,
                 wait_s: float | None = None, checked: bool = False,
                 host: duckdb.DuckDBPyConnection | None = None) -> None:
        """``checked``: the caller opened this file for writing before, in this process, so
        its schema is known to be current (a sweep's later openings skip the check).
        ``host``: attach the file to this connection (``host_connection``) instead of
        opening one; ``close`` detaches it (writable stores only)."""
        self.host = None if read_only else host
        self.path = Path(path)
        self.read_only = read_only
        self.wait_s = wait_s
        self.con: duckdb.DuckDBPyConnection | None = None
        self._depth = 0
        if self.path.is_dir():
            raise StoreError(f"{self.path}: is a folder, not a database file")
        if read_only:
            if not self.path.exists():
                raise StoreError(f"{self.path}: no such database")
            with self._reading():  # check now that it is one of ours
                pass
            return
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise StoreError(f"{self.path}: cannot create its folder: {exc.strerror}") from None
        self.con = connect(self.path, False, wait_s, self.host)
        if checked:
            return
        try:
            prepare_for_writing(self.con, self.path)
        except BaseException:
            self.close()
            raise

    @contextlib.contextmanager
    def _reading(self) -> Iterator[duckdb.DuckDBPyConnection]:
        if self.con is not None:
            yield self.con
            return
        con = connect(self.path, True, self.wait_s)
        try:
            identify(con, self.path)
            self.con = con
            yield con
        finally:
            self.con = None
            con.close()

    def close(self) -> None:
        if self.con is None:
            return
        con, self.con = self.con, None
        if self.host is None:
            con.close()
            return
        con.execute("USE memory")
        con.execute(f"DETACH {ATTACHED}")  # checkpoints the file and lets it go

    def __enter__(self) -> Store:
        if self.read_only:
            if self._depth == 0:
                self._block = self._reading()
                self._block.__enter__()
            self._depth += 1
        return self

    def __exit__(self, *exc) -> None:
        if self.read_only:
            self._depth -= 1
            if self._depth == 0:
                self._block.__exit__(None, None, None)
        else:
            self.close()

    def _writer(self) -> duckdb.DuckDBPyConnection:
        if self.read_only or self.con is None:
            raise StoreError(f"{self.path}: opened read-only (or closed): cannot write")
        return self.con

    # ------------------------------------------------------------------ writing
    def finished_run_ids(self) -> set[str]:
        rows = self.query("SELECT run_id FROM runs WHERE status = 'ok'")
        return set(rows.run_id)

    def write_run(self, tables: Mapping[str, pa.Table]) -> None:
        """Write one run's tables in one transaction (replacing a failed earlier attempt).
        SIGINT and SIGTERM wait until the transaction is committed or rolled back."""
        self.write_runs([tables])

    def write_runs(self, runs: Sequence[Mapping[str, pa.Table]]) -> None:
        """Write several runs' tables in one transaction: all of them or none, each table
        of all the runs in one insert. A commit costs more than its inserts when they are
        small (DuckDB logs rows to its write-ahead log one by one, and writes compressed
        row groups to the file directly only for inserts of a whole row group, 122880
        rows), so runs are cheaper written together (a sweep stages them: abm.staging)."""
        con = self._writer()

        def body():
            for tables, run_ids in _batches(runs):
                self._insert(con, tables, run_ids)

        with deferred_signals():
            self._transaction(con, body)

    @staticmethod
    def _transaction(con: duckdb.DuckDBPyConnection, body) -> None:
        con.begin()
        committed = False
        try:
            body()
            con.commit()
            committed = True
        finally:
            if not committed:
                with contextlib.suppress(duckdb.Error):
                    con.rollback()

    def _insert(self, con, tables: Mapping[str, pa.Table], run_ids: list[str]) -> None:
        earlier = con.execute(
            "SELECT count(*) FROM runs WHERE run_id IN (SELECT unnest(?))", [run_ids]
        ).fetchall()[0][0]
        if earlier:
            for table in self._run_tables():
                con.execute(f"DELETE FROM {table} WHERE run_id IN (SELECT unnest(?))",
                            [run_ids])
        for name, table in tables.items():
            con.register("_incoming", table)
            try:
                con.execute(f"INSERT INTO {name} BY NAME SELECT * FROM _incoming")
            finally:
                con.unregister("_incoming")

    def stored_runs(self, experiments: set[str]) -> pd.DataFrame:
        """run_id, experiment, seed, status, code_version, config_json of these experiments."""
        with self._reading() as con:
            have = _columns(con).get("runs", set())
            code = "code_version" if "code_version" in have else "NULL AS code_version"
            return con.execute(
                f"SELECT run_id, experiment, seed, status, {code}, config_json FROM runs "
                "WHERE experiment IN (SELECT unnest(?))", [sorted(experiments)]).df()

    def delete_runs(self, run_ids: list[str]) -> None:
        """Remove runs from every table, in one transaction."""
        con = self._writer()

        def body():
            for table in self._run_tables():
                con.execute(f"DELETE FROM {table} WHERE run_id IN (SELECT unnest(?))",
                            [run_ids])

        with deferred_signals():
            self._transaction(con, body)

    def record_progress(self, row: Mapping[str, Any]) -> None:
        """Insert or update one sweep's row of ``sweep_progress`` (its own transaction)."""
        con = self._writer()
        values = {**row, "updated_at": _now()}
        columns = ", ".join(values)
        marks = ", ".join("?" for _ in values)
        updates = ", ".join(f"{k} = excluded.{k}" for k in values if k != "sweep_id")
        with deferred_signals():
            con.execute(f"INSERT INTO sweep_progress ({columns}) VALUES ({marks}) "
                        f"ON CONFLICT (sweep_id) DO UPDATE SET {updates}", list(values.values()))

    def _run_tables(self) -> list[str]:
        return [r[0] for r in self._writer().execute(
            "SELECT DISTINCT table_name FROM duckdb_columns() WHERE column_name = 'run_id' "
            "AND database_name = current_database() AND schema_name = 'main'"
        ).fetchall()]

    # ------------------------------------------------------------------ reading
    def query(self, sql: str, params: Mapping[str, Any] | list | None = None) -> pd.DataFrame:
        with self._reading() as con:
            return con.execute(sql, params or []).df()


def read_sql_file(name: str) -> str:
    """A query by file name: a file of the working folder, else one of the packaged
    ``sql/`` queries."""
    path = Path(name)
    if path.is_file():
        try:
            return path.read_text(encoding="utf-8")
        except (UnicodeDecodeError, OSError) as exc:
            raise StoreError(f"{name}: cannot read the SQL file: {exc}") from None
    packaged = sql_files() / Path(name).name
    if Path(name).name == name and packaged.is_file():
        return packaged.read_text(encoding="utf-8")
    known = sorted(p.name for p in sql_files().iterdir() if p.name.endswith(".sql"))
    raise StoreError(f"{name}: no such SQL file (looked in the working folder and the "
                     f"packaged queries: {', '.join(known)})")
