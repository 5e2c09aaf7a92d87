"""Sweeps: run specs -> worker processes -> one writer -> DuckDB.

A spec's run id is a hash of (experiment, resolved config, seed), so a rerun skips what
the database already holds and resumes what is missing. Workers (a local process pool
with the ``spawn`` start method, or Dask distributed) return columnar records; only this
driver writes to DuckDB, each run inside one transaction. A run that raises is recorded as
failed, with its error, and does not stop the sweep.

The driver first puts each finished run it receives on disk beside the database
(``DB.staged/``, abm.staging: about 2 ms a run), so that a run is kept from the moment it
arrives, whatever happens to the driver; the progress bar counts these runs. It commits
the staged runs to DuckDB together, in one transaction with the sweep's progress row, once
``FLUSH_ROWS`` rows wait or ``FLUSH_EVERY_S`` after the first of them arrived (a commit of
a run or two costs about three times what its rows cost in a large one), and removes them
from the staging folder; the next sweep on a database commits the runs a killed sweep left
there before it plans. The driver keeps the file open between commits while runs keep
arriving: closing it checkpoints it. It lets the file go as soon as a reader asks for it
(``abm query``, ``abm summary``, ``abm serve`` and notebooks, whose connections touch the
sweep's lock file while they wait: see ``abm.store.connect``), committing first what is
staged, so the reader sees every run finished before it asked; also after a commit period
without a finished run, and at least every ``RELEASE_EVERY_S``. Runs that finish while a
reader holds the file stay staged and are committed at the next opening (retried with
backoff). The lock file beside the database (``DB.lock``) keeps a second sweep off the
same file.
"""

from __future__ import annotations

import contextlib
import ctypes
import json
import multiprocessing
import os
import queue
import re
import signal
import socket
import sys
import threading
import time
import traceback
import uuid
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import pyarrow as pa

from abm import CODE_VERSION
from abm.config import RunSpec
from abm.records import runs_table
from abm.simulation import run

FINAL_WAIT_S = float(os.environ.get("ABM_FINAL_WAIT_S", "600"))
# The writer commits the staged runs at most this long (s) after the first of them
# arrived, or as soon as about FLUSH_ROWS rows wait (a run counted by its largest table):
# a commit of a run or two costs about three times what its rows cost in a large one
# (Store.write_runs), and opening the file tens of milliseconds.
FLUSH_EVERY_S = float(os.environ.get("ABM_FLUSH_EVERY_S", "5.0"))
FLUSH_ROWS = int(os.environ.get("ABM_FLUSH_ROWS", "1000000"))
# ... and keeps it open between commits for at most this long (s), unless asked for it
RELEASE_EVERY_S = float(os.environ.get("ABM_RELEASE_EVERY_S", "10.0"))
# while it keeps the file, it looks this often (s) whether a reader asks for it
ASKED_EVERY_S = 0.1
DASK_TIMEOUT_S = 10.0
# a killed sweep waits at most this long (s) for each terminated worker to be gone
KILL_JOIN_S = 5.0
DASK_ADDRESS = re.compile(r"^(tcp|tls)://(\[[0-9A-Fa-f:.]+\]|[A-Za-z0-9_.-]+)(:\d{1,5})?$")


class ExecutorError(RuntimeError):
    """The workers cannot be had as asked (one line, for the command line)."""


def simulate(spec: RunSpec) -> dict[str, pa.Table]:
    """Worker entry point: the run's tables; never raises (failures become a runs row)."""
    try:
        return run(spec.config, spec.seed, spec.experiment, spec.swept).tables
    except Exception as exc:  # recorded, not raised: one bad run must not stop a sweep
        return {"runs": runs_table([failed_row(spec, exc)])}


def failed_row(spec: RunSpec, exc: BaseException) -> dict:
    tb = traceback.extract_tb(exc.__traceback__)
    where = f" at {Path(tb[-1].filename).name}:{tb[-1].lineno}" if tb else ""
    return {
        "run_id": spec.run_id,
        "experiment": spec.experiment,
        "seed": spec.seed,
        "status": "failed",
        "error": f"{type(exc).__name__}: {exc}{where}",
        "code_version": CODE_VERSION,
        "swept": ",".join(spec.swept),
        "config": spec.config.to_dict(),
    }


# ---------------------------------------------------------------------------------------
# workers die with their driver
# ---------------------------------------------------------------------------------------
def die_with_parent(parent: int, poll_s: float = 0.5) -> None:
    """Make this process exit when ``parent`` dies (even by SIGKILL): PR_SET_PDEATHSIG on
    Linux, and everywhere a daemon thread that watches ``os.getppid()``."""
    if sys.platform.startswith("linux"):
        with contextlib.suppress(Exception):
            libc = ctypes.CDLL(None, use_errno=True)
            libc.prctl(1, int(signal.SIGKILL), 0, 0, 0)  # 1 = PR_SET_PDEATHSIG

    def watch() -> None:
        while True:
            if os.getppid() != parent:
                os._exit(1)
            time.sleep(poll_s)

    if os.getppid() != parent:
        os._exit(1)
    threading.Thread(target=watch, name="abm-parent-watch", daemon=True).start()


def _worker_init(parent: int) -> None:
    """Pool initializer: Ctrl-C is the driver's to handle; exit when the driver dies."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    die_with_parent(parent)


# ---------------------------------------------------------------------------------------
# executors: submit everything, then take results in completion order
# ---------------------------------------------------------------------------------------
class InlineExecutor:
    """Runs each spec in this process, one after the other (``--workers 1``)."""

    def submit_all(self, fn: Callable, items: list) -> None:
        self._items = iter(items)
        self._fn = fn

    def next_result(self, timeout: float | None = None) -> Any:
        return self._fn(next(self._items))

    def close(self, kill: bool = False) -> None:
        pass


class _QueueExecutor:
    """Futures report into a queue as they finish."""

    def _collect(self, futures: list) -> None:
        self._done: queue.Queue = queue.Queue()
        for future in futures:
            future.add_done_callback(self._done.put)

    def next_result(self, timeout: float | None = None) -> Any:
        """The next finished result, or None when none finished within ``timeout``."""
        try:
            future = self._done.get(timeout=timeout)
        except queue.Empty:
            return None
        return future.result()


class PoolExecutor(_QueueExecutor):
    """A local process pool; workers are spawned (DuckDB is not fork-safe)."""

    def __init__(self, workers: int) -> None:
        import concurrent.futures as cf

        self.pool = cf.ProcessPoolExecutor(
            max_workers=workers, mp_context=multiprocessing.get_context("spawn"),
            initializer=_worker_init, initargs=(os.getpid(),),
        )

    def submit_all(self, fn: Callable, items: list) -> None:
        self._collect([self.pool.submit(fn, item) for item in items])

    def close(self, kill: bool = False) -> None:
        if kill:  # do not wait for runs in progress
            processes = list((getattr(self.pool, "_processes", None) or {}).values())
            for process in processes:
                with contextlib.suppress(Exception):
                    process.terminate()
            for process in processes:
                with contextlib.suppress(Exception):
                    process.join(KILL_JOIN_S)
            # A worker killed while it sent a result leaves the pool's reader thread
            # blocked on the rest of that message, and the interpreter's exit joins that
            # thread: it would hang forever. The workers are gone, so closing this
            # process's own copy of the pipe's write end gives the reader end-of-file.
            if not any(p.is_alive() for p in processes):
                writer = getattr(getattr(self.pool, "_result_queue", None), "_writer", None)
                with contextlib.suppress(Exception):
                    writer.close()
        self.pool.shutdown(wait=not kill, cancel_futures=True)


def check_dask_address(address: str) -> str:
    """``local`` or ``tcp://HOST[:PORT]`` / ``tls://HOST[:PORT]``, else ExecutorError."""
    if address == "local" or DASK_ADDRESS.match(address):
        if not address.startswith("local"):
            port = address.rsplit(":", 1)[-1]
            if port.isdigit() and not 0 < int(port) < 65536:
                raise ExecutorError(f"--dask: port {port} out of range 1..65535")
        return address
    raise ExecutorError(f"--dask: expected 'local', tcp://HOST:PORT or tls://HOST:PORT, "
                        f"got {address!r}")


def dask_security(address: str) -> Any:
    """The ``distributed.security.Security`` of Dask's own configuration (the
    ``distributed.comm.tls.*`` keys, or DASK_DISTRIBUTED__COMM__TLS__* variables) for a
    ``tls://`` address; None otherwise."""
    if not address.startswith("tls://"):
        return None
    from distributed.security import Security

    security = Security()
    missing = [key for key, value in (("ca-file", security.tls_ca_file),
                                      ("client.cert", security.tls_client_cert))
               if not value]
    if missing:
        raise ExecutorError(
            f"--dask {address}: TLS needs Dask's certificates: set distributed.comm.tls."
            f"{', distributed.comm.tls.'.join(missing)} (and client.key) in the Dask config "
            "or as DASK_DISTRIBUTED__COMM__TLS__CA_FILE, ..._CLIENT__CERT, ..._CLIENT__KEY")
    return security


class DaskExecutor(_QueueExecutor):
    """Dask distributed: a scheduler address, or ``local`` for a LocalCluster."""

    def __init__(self, address: str, workers: int, timeout: float = DASK_TIMEOUT_S) -> None:
        import logging

        from dask.distributed import Client, LocalCluster

        check_dask_address(address)
        self.cluster = None
        if address == "local":
            self.cluster = LocalCluster(
                n_workers=workers, threads_per_worker=1, processes=True,
                dashboard_address=None, silence_logs=40,
            )
            self.client = Client(self.cluster)
            return
        security = dask_security(address)
        quiet = logging.getLogger("distributed")
        level = quiet.level
        quiet.setLevel(logging.CRITICAL)  # its retries would print several lines
        try:
            self.client = Client(address, timeout=timeout, security=security)
        except (OSError, TimeoutError) as exc:
            raise ExecutorError(
                f"--dask {address}: no Dask scheduler answered within {timeout:g} s "
                f"({type(exc).__name__}); nothing was written (wait longer with "
                "--dask-timeout or ABM_DASK_TIMEOUT)") from None
        finally:
            quiet.setLevel(level)

    def submit_all(self, fn: Callable, items: list) -> None:
        self._collect([self.client.submit(fn, item, pure=False) for item in items])

    def close(self, kill: bool = False) -> None:
        with contextlib.suppress(Exception):
            self.client.close()
        if self.cluster is not None:
            with contextlib.suppress(Exception):
                self.cluster.close()


def make_executor(workers: int = 1, dask: str | None = None,
                  dask_timeout: float = DASK_TIMEOUT_S
                  ) -> InlineExecutor | PoolExecutor | DaskExecutor:
    if dask:
        return DaskExecutor(dask, max(workers, 1), dask_timeout)
    if workers <= 1:
        return InlineExecutor()
    return PoolExecutor(workers)


# ---------------------------------------------------------------------------------------
# one sweep per database at a time
# ---------------------------------------------------------------------------------------
class SweepLock:
    """An exclusive lock file ``DB.lock`` held for a whole sweep (released by the kernel if
    the process dies); removed when the sweep ends."""

    def __init__(self, db: Path) -> None:
        from abm.store import release_request

        self.path = release_request(db)  # (readers touch it to ask for the database)
        self.fd: int | None = None

    def __enter__(self) -> SweepLock:
        from abm.store import StoreBusyError

        try:
            import fcntl
        except ImportError:  # no advisory locks here: the DuckDB lock still protects the file
            return self
        from abm.store import StoreError

        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
        except OSError as exc:
            raise StoreError(f"{self.path}: cannot create the sweep's lock file: "
                             f"{exc.strerror}") from None
        os.close(fd)
        while True:
            fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError:
                holder = os.read(fd, 64).decode(errors="replace").strip()
                os.close(fd)
                who = f" (a sweep, process {holder})" if holder.isdigit() else " (a sweep)"
                raise StoreBusyError(
                    f"{self.path.with_suffix('')}: the database is in use by another "
                    f"process{who}; wait for it to finish or use another --db") from None
            # the file may have been removed by the sweep that held it: lock the current one
            if os.path.exists(self.path) and os.stat(self.path).st_ino == os.fstat(fd).st_ino:
                break
            os.close(fd)
        os.ftruncate(fd, 0)
        os.write(fd, str(os.getpid()).encode())
        self.fd = fd
        return self

    def __exit__(self, *exc) -> None:
        if self.fd is not None:
            with contextlib.suppress(OSError):
                os.unlink(self.path)
            os.close(self.fd)
            self.fd = None


# ---------------------------------------------------------------------------------------
# the sweep
# ---------------------------------------------------------------------------------------
@dataclass
class SweepReport:
    db: Path
    total: int
    skipped: int
    done: int = 0
    failed: int = 0
    wall_s: float = 0.0
    interrupted: bool = False
    stale_config: int = 0  # runs of these experiments made with other configurations
    stale_engine: int = 0  # ... made by another version of the engine
    replaced: bool = False
    duplicates: int = 0
    sweep_id: str = ""
    recovered: int = 0  # runs a killed sweep had staged, committed by this one
    staged: int = 0  # finished runs left staged (a reader kept the file): the next sweep's

    @property
    def stale(self) -> int:
        return self.stale_config + self.stale_engine


def _condition_key(config: dict) -> str:
    return json.dumps(config, sort_keys=True, separators=(",", ":"))


@dataclass
class Plan:
    """What a sweep would do, from a read-only look at the database."""

    specs: list[RunSpec]
    todo: list[RunSpec]
    finished: set[str]
    stale_config: list[str]
    stale_engine: list[str]
    duplicates: int

    @property
    def stale(self) -> list[str]:
        return sorted(self.stale_config + self.stale_engine)


def unique_specs(specs: Iterable[RunSpec]) -> tuple[list[RunSpec], int]:
    """Specs in order without repeated run ids, and how many repeats were dropped."""
    seen: set[str] = set()
    out, dropped = [], 0
    for spec in specs:
        if spec.run_id in seen:
            dropped += 1
            continue
        seen.add(spec.run_id)
        out.append(spec)
    return out, dropped


def plan(specs: Iterable[RunSpec], db: str | Path, replace: bool = False,
         store: Any = None) -> Plan:
    """Which specs the database lacks, and which stored runs of the same experiments are
    stale: a stored run is stale when its configuration (the seed aside) is none of the
    current conditions of its experiment, or another version of the engine made it. A run
    of a current condition with a seed outside this invocation's seeds is not stale."""
    import pandas as pd

    from abm.staging import Staging
    from abm.store import Store

    unique, duplicates = unique_specs(specs)
    db = Path(db)
    staged = Staging(db).runs() if store is None else []  # (a sweep commits them first)
    if store is None and not db.exists() and not staged:
        return Plan(unique, unique, set(), [], [], duplicates)
    conditions: dict[str, set[str]] = {}
    for spec in unique:
        conditions.setdefault(spec.experiment, set()).add(_condition_key(spec.config.to_dict()))
    if store is not None:
        stored = store.stored_runs(set(conditions))
    else:
        stored = None
        if db.exists():
            with Store(db, read_only=True) as reader:
                stored = reader.stored_runs(set(conditions))
        columns = ["run_id", "experiment", "seed", "status", "code_version", "config_json"]
        frames = [] if stored is None else [stored]
        for table in staged:
            frame = table.select(columns).to_pandas().astype(
                {"run_id": object, "experiment": object, "status": object})
            frames.append(frame[frame.experiment.isin(conditions)])
        stored = pd.concat(frames, ignore_index=True).drop_duplicates("run_id", keep="last")
    stale_config, stale_engine = [], []
    for row in stored.itertuples(index=False):
        if row.code_version != CODE_VERSION:
            stale_engine.append(row.run_id)
            continue
        try:
            key = _condition_key(json.loads(row.config_json))
        except (TypeError, ValueError):
            key = None
        if key not in conditions[row.experiment]:
            stale_config.append(row.run_id)
    finished = set(stored.run_id[stored.status == "ok"])
    if replace:
        finished -= set(stale_config) | set(stale_engine)
    todo = [s for s in unique if s.run_id not in finished]
    return Plan(unique, todo, finished, sorted(stale_config), sorted(stale_engine), duplicates)


class _Writer:
    """Writes finished runs: stages each as it arrives, opens the file, commits what is
    staged, and keeps the file until a reader asks for it, no run came for a commit
    period, or ``RELEASE_EVERY_S``."""

    def __init__(self, db: Path, report: SweepReport, label: str, bar) -> None:
        from abm.staging import Staging

        self.db, self.report, self.label, self.bar = db, report, label, bar
        self.staging = Staging(db)
        self.pending: list[Path] = []  # staged runs, not yet committed
        self.pending_rows = 0
        self.next_try = 0.0
        self.delay = 0.02
        self.started = datetime_now()
        self.status = "running"
        from abm.store import host_connection, release_request

        self.host = host_connection()
        self.store = None  # the open file, between commits
        self.release_at = 0.0
        self.request = release_request(db)  # (the lock file readers touch)
        self.request_seen: int | None = None
        self.next_look = 0.0

    @property
    def holding(self) -> bool:
        return self.store is not None

    def add(self, tables: dict[str, pa.Table]) -> None:
        """A finished run: kept on disk now (counted done or failed), committed later."""
        from abm.store import deferred_signals

        with deferred_signals():  # (a run is staged whole, then counted)
            path = self.staging.put(tables)
            now = time.monotonic()
            if not self.pending:
                self.next_try = now + FLUSH_EVERY_S
            self.pending.append(path)
            self.pending_rows += self.staging.rows(tables)
            if self.pending_rows >= FLUSH_ROWS:
                self.next_try = min(self.next_try, now)
            ok = tables["runs"].column("status")[0].as_py() == "ok"
            self.report.done += ok
            self.report.failed += not ok
            self.bar.set_postfix(failed=self.report.failed, refresh=False)
            self.bar.update(1)

    @property
    def due(self) -> bool:
        """Whether the staged runs are to be committed now."""
        return bool(self.pending) and time.monotonic() >= self.next_try

    def _asked(self) -> bool:
        """Whether a reader touched the sweep's lock file since the file was opened."""
        try:
            return os.stat(self.request).st_mtime_ns != self.request_seen
        except OSError:
            return False

    def release(self) -> None:
        """Close the file (a checkpoint), so that readers can open it; Ctrl-C waits for
        the file to be closed (never a file left attached under another name)."""
        from abm.store import deferred_signals

        if self.store is not None:
            with deferred_signals():
                store, self.store = self.store, None
                store.close()

    def tick(self) -> None:
        """Between commits: let the file go if a reader asks for it (committing first what
        is staged), if no run came for a commit period, or if it has been kept for
        ``RELEASE_EVERY_S``."""
        if self.store is None:
            return
        now = time.monotonic()
        if self.pending:
            if now >= self.next_look:
                self.next_look = now + ASKED_EVERY_S
                if self._asked():
                    self.flush()  # (lets the file go after the commit: a reader asked)
            return
        if now >= self.next_try or now >= self.release_at:
            self.release()
        elif now >= self.next_look:
            self.next_look = now + ASKED_EVERY_S
            if self._asked():
                self.release()

    def timeout(self) -> float | None:
        """How long the driver may wait for the next finished run."""
        now = time.monotonic()
        if self.store is not None:
            return max(0.0, min(self.next_try, self.next_look) - now)
        if self.pending:
            return max(0.0, self.next_try - now)
        return None

    def progress_row(self) -> dict:
        r = self.report
        return {"sweep_id": r.sweep_id, "label": self.label, "total": r.total,
                "skipped": r.skipped, "done": r.done, "failed": r.failed,
                "status": self.status, "pid": os.getpid(), "host": socket.gethostname(),
                "started_at": self.started}

    def flush(self, wait_s: float = 0.25, force: bool = False, final: bool = False) -> bool:
        """Commit the staged runs if the file can be had within ``wait_s``; False if a
        reader holds it (they stay staged, retried after a backoff). ``final``: raise
        StoreBusyError instead."""
        from abm.store import Store, StoreBusyError, deferred_signals

        if not self.pending and not force:
            return True
        if self.store is None:
            try:
                # attached to a connection kept open: cheaper than opening the file each time
                self.store = Store(self.db, wait_s=wait_s, checked=True, host=self.host)
            except StoreBusyError:
                if final:
                    raise
                self.next_try = time.monotonic() + self.delay
                self.delay = min(self.delay * 2, 1.0)
                return False
            self.release_at = time.monotonic() + RELEASE_EVERY_S
            try:
                self.request_seen = os.stat(self.request).st_mtime_ns
            except OSError:
                self.request_seen = None
        store = self.store
        self.delay = 0.02
        keep = False
        try:
            with deferred_signals():  # KeyboardInterrupt only once everything is consistent
                if self.pending:
                    written = self.pending
                    runs = [t for t in map(self.staging.load, written) if t is not None]
                    if runs:
                        store.write_runs(runs)  # one transaction: all of them or none
                    self.pending, self.pending_rows = [], 0
                    self.staging.drop(written)
                store.record_progress(self.progress_row())
            keep = not (final or time.monotonic() >= self.release_at or self._asked())
        finally:
            self.next_try = time.monotonic() + FLUSH_EVERY_S
            if not keep:  # (nor after an error: the file is never left open by one)
                self.release()
        return True


def commit_staged(store: Any, staging: Any) -> int:
    """Commit the runs a killed sweep left staged (abm.staging), ``FLUSH_ROWS`` rows at a
    time; how many."""
    from abm.staging import Staging

    left = staging.left(clean=True)  # (the caller holds the sweep's lock)
    done = 0
    while left:
        batch, rows = [], 0
        while left and (not batch or rows < FLUSH_ROWS):
            path = left.pop(0)
            tables = staging.load(path)
            batch.append((path, tables))
            rows += Staging.rows(tables) if tables is not None else 0
        runs = [tables for _, tables in batch if tables is not None]
        if runs:
            store.write_runs(runs)
        staging.drop([path for path, _ in batch])
        done += len(runs)
    return done


def datetime_now() -> datetime:
    """Now, in UTC, as DuckDB's TIMESTAMP wants it (naive)."""
    return datetime.now(UTC).replace(tzinfo=None)


def sweep(specs: Iterable[RunSpec], db: str | Path, workers: int = 1, dask: str | None = None,
          progress: bool = True, desc: str = "runs", replace: bool = False,
          dask_timeout: float = DASK_TIMEOUT_S) -> SweepReport:
    """Run every spec not yet finished in ``db``; write each result as it arrives.

    Stored runs of the same experiments that are stale (see ``plan``) are kept and
    counted (a finished run is never simulated twice), or with ``replace`` deleted and
    simulated anew. Nothing is created before the workers are ready (a Dask scheduler that
    does not answer leaves no file behind).
    """
    from tqdm import tqdm  # the driver's imports: workers never load DuckDB or pandas

    from abm.staging import Staging
    from abm.store import Store, StoreBusyError

    db = Path(db)
    started = time.perf_counter()
    first = plan(specs, db, replace)
    report = SweepReport(db, len(first.specs), len(first.specs) - len(first.todo),
                         stale_config=len(first.stale_config),
                         stale_engine=len(first.stale_engine),
                         replaced=replace and bool(first.stale), duplicates=first.duplicates,
                         sweep_id=uuid.uuid4().hex[:12])
    if not first.todo and not report.replaced and not Staging(db).left():
        return report  # (runs a killed sweep staged are committed below, even so)
    executor = make_executor(workers, dask, dask_timeout)
    if dask and dask.startswith("tcp://"):
        print(f"abm: warning: {dask}: the traffic to the Dask scheduler and its workers is "
              "neither encrypted nor authenticated (use tls:// with Dask's TLS configuration)",
              file=sys.stderr)
    bar = writer = None
    try:
        with SweepLock(db):
            with Store(db) as store:  # the plan again, under the lock, then the deletions
                report.recovered = commit_staged(store, Staging(db))  # a killed sweep's
                now = plan(first.specs, db, replace, store=store)
                if replace and now.stale:
                    store.delete_runs(now.stale)
            todo = now.todo
            report.skipped = len(now.specs) - len(todo)
            report.stale_config, report.stale_engine = len(now.stale_config), len(
                now.stale_engine)
            bar = tqdm(total=len(todo), desc=desc, unit="run", disable=not progress,
                       file=sys.stderr, dynamic_ncols=True)
            writer = _Writer(db, report, desc, bar)
            writer.flush(wait_s=FINAL_WAIT_S, force=True, final=True)  # the progress row
            received = 0
            broken: ExecutorError | None = None
            try:
                if todo:
                    executor.submit_all(simulate, todo)
                while received < len(todo):
                    tables = executor.next_result(writer.timeout())
                    if tables is not None:
                        writer.add(tables)
                        received += 1
                    if writer.due:
                        writer.flush()
                    writer.tick()
                writer.status = "done"
            except KeyboardInterrupt:
                report.interrupted = True
                writer.status = "interrupted"
                executor.close(kill=True)
            except Exception as exc:
                import concurrent.futures.process as cfp

                import duckdb

                if isinstance(exc, cfp.BrokenProcessPool):  # a worker was killed (memory?)
                    broken = ExecutorError(
                        "a worker process died (killed, or out of memory?); the finished runs "
                        "are kept: rerun the same command to resume")
                elif not isinstance(exc, duckdb.InterruptException):
                    raise
                report.interrupted = True  # DuckDB's own name for Ctrl-C
                writer.status = "interrupted"
                executor.close(kill=True)
            # the finished runs still waiting, and the final progress row
            try:
                writer.flush(wait_s=FINAL_WAIT_S if not report.interrupted else 5.0,
                             force=True, final=True)
            except KeyboardInterrupt:
                report.interrupted = True
            except StoreBusyError:
                if not report.interrupted:
                    raise  # after Ctrl-C, runs a reader kept out stay staged, for the resume
            report.staged = len(writer.pending)
            if broken is not None:
                raise broken
    finally:
        if bar is not None:
            bar.close()
        if writer is not None:
            with contextlib.suppress(Exception):
                writer.release()
            writer.host.close()
        executor.close(kill=report.interrupted)
    report.wall_s = time.perf_counter() - started
    return report
