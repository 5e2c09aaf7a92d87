"""A local web page of a database's runs: ``abm serve DB [--port P] [--host H]``.

The standard library's ThreadingHTTPServer serves:

* ``/``: the runs with their outcomes (filterable by experiment and class), the
  summary table (``sql/summary.sql``) and the progress of a sweep writing to the file,
  refreshed every two seconds by the page;
* ``/run/RUN_ID``: the run's view (the page ``abm view`` writes);
* ``/api/progress``, ``/api/runs?experiment=E&class=C``, ``/api/summary``: JSON.

The database is never held between requests: each request opens it read-only, reads,
and closes it, so that a sweep's writer can take the file between its commits. A locked
file (a writer committing, or a sweep keeping it between commits: the retry asks it to
let the file go, ``abm.store.ask_for_release``) is retried for up to ``LOCK_RETRY_S``;
after that the request answers 503 and the page tries again at its next refresh. Sweep
progress comes from the table ``sweep_progress`` (sweep_id, total, done, failed,
started_at, updated_at) when the file has it, else from the counts of ``runs``.

``abm run CONFIG --live`` (``serve_live``) serves one run while it is simulated
(``analysis.view.live.LiveRun``), on 127.0.0.1 only:

* ``/``: the view in live mode (opening it starts the run);
* ``/api/chunks?from=K&wait=S``: the chunks from the K-th on, waiting up to S seconds
  (at most ``MAX_WAIT_S``) for a new one, with the run's status;
* ``/api/status``: simulated time, chunks so far, paused, speed, done, error;
* ``POST /api/control`` ``{"pause": true|false, "speed": X}`` (JSON, same origin): the
  page's pause and speed; a pause answers once the simulation stands still.
"""

from __future__ import annotations

import contextlib
import datetime as dt
import json
import math
import signal
import sys
import threading
import time
from collections.abc import Iterator
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from importlib import resources
from pathlib import Path
from typing import Any
from urllib.parse import parse_qs, unquote, urlsplit

import duckdb

from abm.store import ask_for_release

LOCK_RETRY_S = 3.0
LOCAL_HOSTS = {"127.0.0.1", "localhost", "::1"}
RUN_COLUMNS = ["run_id", "experiment", "seed", "status", "game", "p_sigma", "p_s", "r0",
               "n_robots", "t_end", "n_a_end", "n_b_end", "n_u_end", "n_words_created",
               "converged", "t_conv", "class", "record_trajectories", "record_contacts",
               "wall_s", "error"]
MAX_RUNS = 5000


class ServeError(RuntimeError):
    """The server cannot start as asked (one line, for the command line)."""


class DatabaseBusyError(RuntimeError):
    """The database stayed locked by a writer for longer than the retry window."""


@contextlib.contextmanager
def read_only(path: str | Path, retry_s: float | None = None
              ) -> Iterator[duckdb.DuckDBPyConnection]:
    """A short-lived read-only connection, retried while a writer holds the lock (for
    ``retry_s``, default ``LOCK_RETRY_S``); closed on leaving the block."""
    deadline = time.monotonic() + (LOCK_RETRY_S if retry_s is None else retry_s)
    pause = 0.01
    while True:
        try:
            con = duckdb.connect(str(path), read_only=True)
            break
        except duckdb.IOException as exc:
            text = str(exc)
            if "lock" not in text.lower():
                raise
            ask_for_release(Path(path))  # a sweep keeping the file between commits lets it go
            if time.monotonic() >= deadline:
                raise DatabaseBusyError(
                    f"{path}: locked by a writer ({text.splitlines()[0]})") from None
            time.sleep(pause)
            pause = min(2 * pause, 0.2)
    try:
        with contextlib.suppress(duckdb.Error):
            con.execute("SET enable_progress_bar = false")
        yield con
    finally:
        con.close()


def _tables(con: duckdb.DuckDBPyConnection) -> set[str]:
    return {r[0] for r in con.execute("SELECT table_name FROM duckdb_tables()").fetchall()}


def _plain(value: Any) -> Any:
    """A JSON-ready value (NaN and NA -> None, datetimes -> epoch seconds)."""
    if value is None:
        return None
    if isinstance(value, dt.datetime):
        if value.tzinfo is None:  # a naive TIMESTAMP: taken as UTC
            value = value.replace(tzinfo=dt.UTC)
        return value.timestamp()
    if hasattr(value, "item") and not isinstance(value, str | bytes):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    try:
        if value != value:  # pandas NA and friends
            return None
    except (TypeError, ValueError):
        return None
    return value


def _rows(con: duckdb.DuckDBPyConnection, sql: str, params: list | None = None
          ) -> tuple[list[str], list[list[Any]]]:
    cur = con.execute(sql, params or [])
    names = [d[0] for d in cur.description]
    return names, [[_plain(v) for v in row] for row in cur.fetchall()]


# ------------------------------------------------------------------ what the API answers
def progress(con: duckdb.DuckDBPyConnection, now: float | None = None) -> dict[str, Any]:
    """Counts of ``runs`` and, when the table exists, every sweep's progress with its rate
    (runs per second since it started) and the time left at that rate."""
    now = time.time() if now is None else now
    tables = _tables(con)
    counts = {"runs": 0, "ok": 0, "failed": 0, "experiments": 0}
    if "runs" in tables:
        n, ok, failed, experiments = con.execute(
            "SELECT count(*), count(*) FILTER (WHERE status = 'ok'), "
            "count(*) FILTER (WHERE status <> 'ok'), count(DISTINCT experiment) FROM runs"
        ).fetchone()
        counts = {"runs": n, "ok": ok, "failed": failed, "experiments": experiments}
    sweeps = None
    if "sweep_progress" in tables:
        names, rows = _rows(con, "SELECT * FROM sweep_progress ORDER BY updated_at DESC "
                                 "LIMIT 20")
        sweeps = []
        for row in rows:
            s = dict(zip(names, row, strict=True))
            total, done = s.get("total") or 0, s.get("done") or 0
            failed = s.get("failed") or 0
            started, updated = s.get("started_at"), s.get("updated_at")
            elapsed = (updated - started) if started is not None and updated is not None else None
            rate = done / elapsed if elapsed and elapsed > 0 else None
            left = max(total - done - failed, 0)
            s.update(
                elapsed_s=elapsed, rate_per_s=rate, left=left,
                time_left_s=(left / rate) if rate else (0.0 if left == 0 else None),
                finished=left == 0,
                updated_ago_s=(now - updated) if updated is not None else None)
            sweeps.append(s)
    return {"now": now, "counts": counts, "sweeps": sweeps}


def runs(con: duckdb.DuckDBPyConnection, experiment: str | None = None,
         klass: str | None = None, limit: int = MAX_RUNS) -> dict[str, Any]:
    """The runs with their outcomes (optionally of one experiment and one class; class
    'none' selects the runs without one), and the choices of both filters."""
    if "runs" not in _tables(con):
        return {"runs": [], "columns": [], "total": 0, "experiments": [], "classes": []}
    have = {r[0] for r in con.execute(
        "SELECT column_name FROM duckdb_columns() WHERE table_name = 'runs'").fetchall()}
    columns = [c for c in RUN_COLUMNS if c in have]
    where, params = [], []
    if experiment:
        where.append("experiment = ?")
        params.append(experiment)
    if klass and "class" in have:
        if klass == "none":
            where.append('"class" IS NULL')
        else:
            where.append('"class" = ?')
            params.append(klass)
    clause = f" WHERE {' AND '.join(where)}" if where else ""
    total = con.execute(f"SELECT count(*) FROM runs{clause}", params).fetchone()[0]
    select = ", ".join(f'"{c}"' for c in columns)
    _, rows = _rows(con, f"SELECT {select} FROM runs{clause} ORDER BY experiment, seed, run_id "
                         f"LIMIT {int(limit)}", params)
    experiments = [r[0] for r in con.execute(
        "SELECT DISTINCT experiment FROM runs ORDER BY 1").fetchall()]
    classes = ([r[0] for r in con.execute(
        'SELECT DISTINCT coalesce("class", \'none\') FROM runs ORDER BY 1').fetchall()]
        if "class" in have else [])
    return {"runs": rows, "columns": columns, "total": total, "experiments": experiments,
            "classes": classes}


def summary(con: duckdb.DuckDBPyConnection) -> dict[str, Any]:
    """``sql/summary.sql``: one line per condition."""
    from abm.store import read_sql_file

    if "runs" not in _tables(con):
        return {"columns": [], "rows": []}
    try:
        names, rows = _rows(con, read_sql_file("summary.sql"))
    except duckdb.Error as exc:  # a file of an older schema
        return {"columns": [], "rows": [], "error": str(exc).splitlines()[0]}
    return {"columns": names, "rows": rows}


# ------------------------------------------------------------------ the server
class Handler(BaseHTTPRequestHandler):
    """One request, one short read-only connection; the answer is sent after closing it.

    HTTP/1.0 (one request per connection) and a socket timeout keep every handler thread
    short, so that stopping the server waits for the requests in flight and no more."""

    server: ViewServer
    timeout = 30

    def log_message(self, format: str, *args: Any) -> None:  # noqa: A002
        if self.server.verbose:
            super().log_message(format, *args)

    def _send(self, status: int, body: bytes, ctype: str) -> None:
        self.send_response(status)
        self.send_header("Content-Type", ctype)
        self.send_header("Content-Length", str(len(body)))
        self.send_header("Cache-Control", "no-store")
        self.end_headers()
        if self.command != "HEAD":
            self.wfile.write(body)

    def _json(self, status: int, payload: Any) -> None:
        body = json.dumps(payload, allow_nan=False, default=str).encode()
        self._send(status, body, "application/json; charset=utf-8")

    def _page(self, status: int, text: str) -> None:
        self._send(status, text.encode("utf-8"), "text/html; charset=utf-8")

    def do_HEAD(self) -> None:  # noqa: N802
        self.do_GET()

    def do_GET(self) -> None:  # noqa: N802
        url = urlsplit(self.path)
        query = {k: v[-1] for k, v in parse_qs(url.query).items()}
        path = url.path
        try:
            if path in ("/", "/index.html"):
                self._page(200, listing_page(self.server.db))
            elif path == "/api/progress":
                with read_only(self.server.db) as con:
                    answer = progress(con)
                self._json(200, answer)
            elif path == "/api/runs":
                with read_only(self.server.db) as con:
                    answer = runs(con, query.get("experiment") or None,
                                  query.get("class") or None)
                self._json(200, answer)
            elif path == "/api/summary":
                with read_only(self.server.db) as con:
                    answer = summary(con)
                self._json(200, answer)
            elif path.startswith("/run/"):
                self._run(unquote(path[len("/run/"):]))
            elif path == "/favicon.ico":
                self._send(204, b"", "image/x-icon")
            else:
                self._json(404, {"error": f"no such page: {path}"})
        except DatabaseBusyError as exc:
            self._json(503, {"error": str(exc), "busy": True})
        except (duckdb.Error, OSError) as exc:
            self._json(500, {"error": str(exc).splitlines()[0]})

    def _run(self, run_id: str) -> None:
        from analysis.view import ViewError, run_html

        with read_only(self.server.db) as con:
            try:
                text, status = run_html(con, run_id), 200
            except ViewError as exc:
                message = str(exc).removeprefix("--run: ")
                text = (f"<!DOCTYPE html><meta charset='utf-8'><title>abm view</title>"
                        f"<p>{_escape(message)}</p><p><a href='/'>all runs</a></p>")
                status = 404
        self._page(status, text)


def _escape(text: str) -> str:
    import html

    return html.escape(text)


class ViewServer(ThreadingHTTPServer):
    daemon_threads = False  # server_close() waits for the requests in flight
    block_on_close = True
    allow_reuse_address = True

    def __init__(self, db: str | Path, host: str = "127.0.0.1", port: int = 8765,
                 verbose: bool = False) -> None:
        self.db = Path(db)
        self.verbose = verbose
        family_host = host
        if ":" in host:  # IPv6
            import socket

            self.address_family = socket.AF_INET6
        super().__init__((family_host, port), Handler)

    @property
    def url(self) -> str:
        host, port = self.server_address[:2]
        host = f"[{host}]" if ":" in str(host) else host
        return f"http://{host}:{port}/"


def listing_page(db: Path) -> str:
    template = resources.files("analysis.view").joinpath("assets", "runs.html").read_text()
    return template.replace("__DB__", _escape(str(db)))


def start(db: str | Path, host: str = "127.0.0.1", port: int = 0,
          verbose: bool = False) -> tuple[ViewServer, threading.Thread]:
    """Start a server in a background thread (for tests and scripts)."""
    server = ViewServer(db, host, port, verbose)
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    return server, thread


def serve(db: str | Path, host: str = "127.0.0.1", port: int = 8765) -> int:
    """Serve ``db`` until Ctrl-C (the ``abm serve`` command)."""
    db = Path(db)
    if not db.is_file():
        raise ServeError(f"{db}: no such database")
    try:
        with read_only(db) as con:
            con.execute("SELECT count(*) FROM duckdb_tables()").fetchone()
    except DatabaseBusyError:
        pass  # a sweep is writing: the page will wait for it
    except duckdb.Error as exc:
        raise ServeError(f"{db}: cannot open the database: {str(exc).splitlines()[0]}") from None
    if not 0 <= port <= 65535:
        raise ServeError(f"--port: expected 0 to 65535, got {port}")
    if host not in LOCAL_HOSTS:
        print(f"warning: --host {host}: every machine that can reach this one may read "
              f"{db} through this server (no authentication)", file=sys.stderr)
    try:
        server = ViewServer(db, host, port)
    except OSError as exc:
        raise ServeError(f"cannot listen on {host}:{port}: {exc.strerror or exc}") from None
    print(f"serving {db} at {server.url} (Ctrl-C to stop)", flush=True)
    try:
        server.serve_forever()
    except KeyboardInterrupt:
        print("stopped", file=sys.stderr)
    finally:
        server.server_close()
    return 0


# ------------------------------------------------------------------ abm run --live
MAX_WAIT_S = 10.0  # the longest a request for chunks waits for a new one
MAX_BODY = 4096


class LiveHandler(Handler):
    """The live page, its chunks and its controls (``LiveRun``). Requests must name this
    machine's loopback as their host (a page of another site whose name is made to point
    here, DNS rebinding, is refused)."""

    server: LiveServer

    def _local_host(self) -> bool:
        port = self.server.server_address[1]
        if self.headers.get("Host") in {f"127.0.0.1:{port}", f"localhost:{port}"}:
            return True
        self._json(403, {"error": "this server answers requests for 127.0.0.1 only"})
        return False

    def do_GET(self) -> None:  # noqa: N802
        if not self._local_host():
            return
        url = urlsplit(self.path)
        query = {k: v[-1] for k, v in parse_qs(url.query).items()}
        live = self.server.live
        if url.path in ("/", "/index.html"):
            from analysis.view import page_html

            if self.command == "GET":
                live.start()  # the run starts when its page is first opened
            self._page(200, page_html(live.page_chunk()))
        elif url.path == "/api/chunks":
            try:
                since = int(query.get("from", "0"))
                wait = min(max(float(query.get("wait", "0")), 0.0), MAX_WAIT_S)
            except ValueError:
                self._json(400, {"error": "from: expected an integer, wait: seconds"})
                return
            if since < 0 or not math.isfinite(wait):
                self._json(400, {"error": "from: expected an integer >= 0"})
                return
            chunks, status = live.chunks_since(since, wait)
            self._json(200, {"chunks": chunks, "status": status})
        elif url.path == "/api/status":
            self._json(200, live.status())
        elif url.path == "/favicon.ico":
            self._send(204, b"", "image/x-icon")
        else:
            self._json(404, {"error": f"no such page: {url.path}"})

    def do_POST(self) -> None:  # noqa: N802
        """``/api/control`` {pause: bool, speed: simulated seconds per second}: JSON only
        (a cross-site form cannot send it without the browser asking first), from this
        page's origin."""
        if not self._local_host():
            return
        if urlsplit(self.path).path != "/api/control":
            self._json(404, {"error": f"no such endpoint: {self.path}"})
            return
        origin = self.headers.get("Origin")
        if origin is not None and urlsplit(origin).netloc != self.headers.get("Host"):
            self._json(403, {"error": "another site's page may not control this run"})
            return
        if not (self.headers.get("Content-Type") or "").startswith("application/json"):
            self._json(415, {"error": "expected a JSON body (Content-Type: application/json)"})
            return
        try:
            length = int(self.headers.get("Content-Length") or 0)
            if not 0 < length <= MAX_BODY:
                raise ValueError("expected a small JSON object")
            body = json.loads(self.rfile.read(length))
            if not isinstance(body, dict) or set(body) - {"pause", "speed"}:
                raise ValueError("expected {pause: true|false, speed: number}")
            pause, speed = body.get("pause"), body.get("speed")
            if pause is not None and not isinstance(pause, bool):
                raise ValueError("pause: expected true or false")
            if speed is not None and (isinstance(speed, bool)
                                      or not isinstance(speed, int | float)):
                raise ValueError("speed: expected a number")
            status = self.server.live.control(pause=pause, speed=speed)
        except ValueError as exc:  # json.JSONDecodeError too
            self._json(400, {"error": str(exc).splitlines()[0]})
            return
        self._json(200, status)


class LiveServer(ThreadingHTTPServer):
    """The live page of one run, on this machine's loopback only."""

    daemon_threads = True  # a request waiting for chunks does not hold the exit
    block_on_close = False
    allow_reuse_address = True

    def __init__(self, live: Any, port: int = 8765, verbose: bool = False) -> None:
        self.live = live
        self.verbose = verbose
        super().__init__(("127.0.0.1", port), LiveHandler)

    @property
    def url(self) -> str:
        host, port = self.server_address[:2]
        return f"http://{host}:{port}/"


def _interrupt(signum: int, frame: Any) -> None:
    raise KeyboardInterrupt


def start_live(live: Any, port: int = 0) -> tuple[LiveServer, threading.Thread]:
    """Serve ``live`` (a ``LiveRun``) in a background thread (for tests and scripts)."""
    server = LiveServer(live, port)
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    return server, thread


def serve_live(spec: Any, speed: float = 20.0, port: int = 8765,
               db: str | Path | None = None) -> int:
    """``abm run CONFIG --live``: simulate the run ``spec`` (a ``RunSpec``) while its page,
    at the printed address, shows it; write its tables to ``db`` at its end; serve until
    Ctrl-C. Exit code 0, or 130 when stopped before the end with a ``db`` to write."""
    from abm.store import Store
    from analysis.view.live import LiveRun, check_speed

    try:
        check_speed(speed)
    except ValueError as exc:
        raise ServeError(str(exc)) from None
    if not 0 <= port <= 65535:
        raise ServeError(f"--port: expected 0 to 65535, got {port}")
    if db is not None:
        Store(db).close()  # a database this run can be written to (else exit 2 now)
    live = LiveRun(spec, speed=speed)
    try:
        server = LiveServer(live, port)
    except OSError as exc:
        raise ServeError(f"cannot listen on 127.0.0.1:{port}: {exc.strerror or exc}") from None
    written = threading.Event()

    def at_the_end() -> None:
        live.wait()
        if live.error:
            print(f"abm: error: the run failed: {live.error}", file=sys.stderr, flush=True)
            return
        where = ""
        if db is not None:
            with Store(db) as store:
                store.write_run(live.result)
            where = f"; written to {db}"
        written.set()
        print(f"run {live.run_id} ended at t = {live.sim.t_end:g} s{where} (the page replays "
              "it; Ctrl-C to stop)", flush=True)

    threading.Thread(target=at_the_end, name="abm-live-end", daemon=True).start()
    print(f"live: run {live.run_id} ({spec.experiment}, seed {spec.seed}) at {server.url} "
          f"({speed:g} simulated s per s; the run starts when the page is opened; "
          "Ctrl-C to stop)", flush=True)
    previous = None
    if threading.current_thread() is threading.main_thread():  # SIGTERM stops it as Ctrl-C
        previous = signal.signal(signal.SIGTERM, _interrupt)
    try:
        server.serve_forever()
    except KeyboardInterrupt:
        print("stopped", file=sys.stderr)
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)
        live.close()
        server.server_close()
    if db is not None and live.done and not live.error:
        written.wait(60)  # a write under way is finished, not cut
    if db is not None and not written.is_set():
        print(f"the run did not end: nothing written to {db}", file=sys.stderr)
        return 130
    return 0
