"""A run watched while it is simulated (``abm run CONFIG --live``).

``LiveRun`` advances one ``Simulation`` in a background thread with ``run(until=...)``,
paced by the wall clock at ``speed`` simulated seconds per wall second (as fast as it can
when it cannot keep up), and after every step packs what is new as one chunk of the page's
format (``encode.py``): the segments and events of the window ``[t_prev, t_now)``, read by
``run_chunk`` from an in-memory DuckDB holding the run's tables so far
(``Simulation.tables_so_far``), every robot's record extended to ``t_now``. The page
appends the chunks in order (``Model.append``), so what it holds is the recorded run up to
``t_now``: the same simulation, the same numbers. The last chunk comes from the run's
final tables, which ``result`` keeps (``--db`` writes them).

Pausing stops the thread between two steps (``control`` returns once it has), so that the
simulated time stands still while the page is paused; a new speed takes effect at the next
step. The failed robots of a chunk are the simulation's own (``Failures``), not read back
from the segments.
"""

from __future__ import annotations

import math
import threading
import time
from typing import Any

import duckdb
import pyarrow as pa
import pyarrow.compute as pc

from abm import CODE_VERSION
from abm.config import RunSpec
from abm.provenance import provenance, started_now
from abm.simulation import Simulation
from abm.store import schema_sql
from analysis.view.data import run_chunk

# the tables a chunk is read from, with the column that times their rows
CHUNK_TABLES = {"runs": None, "segments": "t1", "words": "t_created", "games": "t",
                "categories": "t", "commitment_events": "t", "snapshots": "t"}
MAX_SPEED = 1e6
MAX_CHUNKS = 64  # chunks in one answer (a page opened late catches up in several)


class LiveRun:
    """One run simulated in a background thread, as a growing list of chunks."""

    def __init__(self, spec: RunSpec, speed: float = 20.0, tick_s: float = 0.4,
                 max_step_s: float = 60.0) -> None:
        config = spec.config
        if not config.record_trajectories:  # the view draws the segments
            config = config.replace(record_trajectories=True)
        self.spec = RunSpec(spec.experiment, config, spec.seed, spec.swept)
        self.run_id = self.spec.run_id
        self.sim = Simulation(config, spec.seed)
        self.sim.start()
        self.speed = check_speed(speed)
        self.tick_s = tick_s
        self.max_step_s = max_step_s
        self.chunks: list[dict[str, Any]] = []
        self.t = 0.0  # the end of the last chunk's window
        self.result: dict[str, pa.Table] | None = None  # the final tables, at the end
        self.error: str | None = None
        self.compute_s = 0.0
        self.started_at = started_now()
        self._cond = threading.Condition()
        self._paused = False
        self._idle = True  # the thread is not inside a step
        self._stopping = False
        self._rebase = True
        self._thread: threading.Thread | None = None
        self._con = duckdb.connect(":memory:")  # used by one thread at a time
        self._con.execute(schema_sql())
        self.first = self._chunk(0.0, 0.0, self.sim.tables_so_far(self.run_id, self._row()),
                                 meta=True)

    # ------------------------------------------------------------------ state
    @property
    def started(self) -> bool:
        return self._thread is not None

    @property
    def done(self) -> bool:
        return self.result is not None or self.error is not None

    def status(self) -> dict[str, Any]:
        with self._cond:
            return {"run_id": self.run_id, "t": self.t, "t_max": self.spec.config.t_max,
                    "chunks": len(self.chunks), "started": self.started,
                    "paused": self._paused, "speed": self.speed, "done": self.done,
                    "error": self.error}

    def start(self) -> None:
        """Begin simulating (once; later calls do nothing)."""
        with self._cond:
            if self._thread is not None:
                return
            self._thread = threading.Thread(target=self._loop, name="abm-live", daemon=True)
            self._thread.start()

    def control(self, pause: bool | None = None, speed: float | None = None,
                timeout: float = 30.0) -> dict[str, Any]:
        """Pause or resume, change the speed; a pause returns once no step is running
        (the simulated time then stands still until a resume)."""
        with self._cond:
            if speed is not None:
                self.speed = check_speed(speed)
                self._rebase = True
            if pause is not None and pause != self._paused:
                self._paused = pause
                self._rebase = True
            self._cond.notify_all()
        if pause is False:
            self.start()
        if pause:
            deadline = time.monotonic() + timeout
            with self._cond:
                while self.started and not self._idle and not self.done:
                    left = deadline - time.monotonic()
                    if left <= 0:
                        break
                    self._cond.wait(left)
        return self.status()

    def chunks_since(self, k: int, wait_s: float = 0.0
                     ) -> tuple[list[dict[str, Any]], dict[str, Any]]:
        """Chunks from the k-th on (waiting up to ``wait_s`` for one when there is none
        yet and the run goes on) and the status."""
        deadline = time.monotonic() + wait_s
        with self._cond:
            while len(self.chunks) <= k and not self.done:
                left = deadline - time.monotonic()
                if left <= 0:
                    break
                self._cond.wait(left)
            out = self.chunks[k:k + MAX_CHUNKS]
        return out, self.status()

    def wait(self, timeout: float | None = None) -> bool:
        """Wait until the run has ended (True) or ``timeout`` passed (False)."""
        deadline = None if timeout is None else time.monotonic() + timeout
        with self._cond:
            while not self.done:
                left = None if deadline is None else deadline - time.monotonic()
                if left is not None and left <= 0:
                    return False
                self._cond.wait(left)
        return True

    def close(self, timeout: float = 30.0) -> None:
        """Stop the thread (the run stays where it is)."""
        with self._cond:
            self._stopping = True
            self._cond.notify_all()
        if self._thread is not None:
            self._thread.join(timeout)
        if self._thread is None or not self._thread.is_alive():
            self._con.close()

    # ------------------------------------------------------------------ the thread
    def _loop(self) -> None:
        sim = self.sim
        wall0, sim0 = time.monotonic(), sim.env.now
        try:
            while True:
                with self._cond:
                    while self._paused and not self._stopping:
                        self._idle = True
                        self._cond.notify_all()
                        self._cond.wait()
                    if self._stopping:
                        return
                    self._idle = False
                    if self._rebase:
                        wall0, sim0, self._rebase = time.monotonic(), sim.env.now, False
                    speed = self.speed
                now = sim.env.now
                target = sim0 + (time.monotonic() - wall0) * speed
                if target > now:  # at most max_step_s at once: the page sees it move
                    started = time.perf_counter()
                    sim.run(until=min(target, now + self.max_step_s))
                    self.compute_s += time.perf_counter() - started
                if sim.finished:
                    self._finish()
                    return
                if sim.env.now > self.t:
                    t_to = sim.env.now
                    chunk = self._chunk(self.t, t_to, sim.tables_so_far(
                        self.run_id, self._row(), since=self.t))
                    self._publish(chunk, t_to)
                behind = target - sim.env.now
                if behind > speed * 1.0:  # it cannot keep up: as fast as it can, from here
                    wall0, sim0 = time.monotonic() - 1.0, sim.env.now  # (a second ahead)
                with self._cond:
                    self._idle = True
                    self._cond.notify_all()
                    if behind <= 0 and not self._paused and not self._stopping:
                        self._cond.wait(self.tick_s)
        except Exception as exc:  # shown by the page and the command line
            with self._cond:
                self.error = f"{type(exc).__name__}: {exc}"
                self._idle = True
                self._cond.notify_all()

    def _finish(self) -> None:
        sim = self.sim
        summary = self._row(final=True)
        tables = sim.tables(self.run_id, summary)
        chunk = self._chunk(self.t, math.inf, tables, meta=True)
        with self._cond:
            self.result = tables
        self._publish(chunk, sim.t_end)

    def _publish(self, chunk: dict[str, Any], t_to: float) -> None:
        with self._cond:
            chunk["seq"] = len(self.chunks)
            self.chunks.append(chunk)
            self.t = t_to
            self._cond.notify_all()

    # ------------------------------------------------------------------ chunks
    def _row(self, final: bool = False) -> dict[str, Any]:
        """The runs row so far (``final``: the row ``abm.simulation.run`` makes)."""
        sim, spec = self.sim, self.spec
        n_u, n_a, n_b = sim.swarm.counts()
        row = {"run_id": self.run_id, "experiment": spec.experiment, "seed": spec.seed,
               "status": "ok" if final else "running", "error": None,
               "code_version": CODE_VERSION, **provenance(), "started_at": self.started_at,
               "swept": ",".join(spec.swept), "t_end": sim.env.now, "wall_s": self.compute_s,
               "n_a_end": n_a, "n_b_end": n_b, "n_u_end": n_u, "game_kind": sim.game.kind}
        if final:
            row["n_events"] = sim.n_events
            row.update(sim.game.summary())
        row["config"] = spec.config.to_dict()
        return row

    def _chunk(self, t_from: float, t_to: float, tables: dict[str, pa.Table],
               meta: bool = False) -> dict[str, Any]:
        """The window [t_from, t_to) of ``tables`` as one chunk: every robot's record
        reaches ``t_to`` (the run's end for the last one); ``meta`` only when asked."""
        con = self._con  # the store's tables, holding this window's rows only
        for name, column in CHUNK_TABLES.items():
            con.execute(f"DELETE FROM {name}")
            if name not in tables:
                continue
            table = tables[name]
            if column is not None and t_from > 0:
                table = table.filter(pc.greater_equal(table[column], t_from))
            con.register("_incoming", table)
            con.execute(f"INSERT INTO {name} BY NAME SELECT * FROM _incoming")
            con.unregister("_incoming")
        chunk = run_chunk(con, self.run_id, window=(t_from, t_to), contacts=False)
        t_end = self.sim.env.now if math.isinf(t_to) else t_to
        n = self.sim.config.n_robots
        chunk["ends"] = [t_end] * n
        chunk["t_end"] = t_end
        failures = self.sim.failures
        chunk["failed"] = [[r, float(failures.times[r])] for r in range(n)
                           if failures.active and failures.failed[r]
                           and t_from <= failures.times[r] < t_to]
        if not meta:
            del chunk["meta"]
        return chunk

    def page_chunk(self) -> dict[str, Any]:
        """The page's embedded chunk: the run's description, the live endpoints."""
        chunk = dict(self.first)
        chunk["live"] = {"chunks_url": "api/chunks", "control_url": "api/control",
                         "status": self.status()}
        return chunk


def check_speed(speed: float) -> float:
    """Simulated seconds per wall second: a finite number in (0, MAX_SPEED]."""
    speed = float(speed)
    if not (math.isfinite(speed) and 0 < speed <= MAX_SPEED):
        raise ValueError(f"--speed: expected simulated seconds per second in (0, "
                         f"{MAX_SPEED:g}], got {speed:g}")
    return speed
