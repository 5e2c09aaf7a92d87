"""One run: ``run(config, seed)`` -> Arrow tables. A pure function of (config, seed)."""

from __future__ import annotations

import contextlib
import copy
import gc
import math
import time
from dataclasses import dataclass
from typing import Any

import pyarrow as pa
import simpy

from abm import CODE_VERSION
from abm.avoidance import SCAN_S, Avoidance
from abm.commitments import Commitments
from abm.config import Config
from abm.contacts import contacts_table
from abm.context import RunContext, StepClock
from abm.environment import Failures, Sources
from abm.interactions import NestCommunication
from abm.motion import NEST, T0, T1, Arena, cut
from abm.provenance import provenance, started_now
from abm.records import RunRecords
from abm.registry import BEHAVIOURS, GAMES
from abm.speaking import Speaking
from abm.streams import Streams
from abm.swarm import Swarm

INDEX_PERIOD_S = 1.0  # the neighbour index is rebuilt at most once per simulated second


@contextlib.contextmanager
def collector_paused():
    """Python's cyclic garbage collector off while the engine runs, as before after it.

    A run allocates millions of short-lived objects and keeps hundreds of thousands of
    long-lived ones (plans, random-draw buffers, processes), so the collector's passes
    over the old generations cost a quarter of a 10000-robot run while finding nothing:
    the engine makes no reference cycles beyond a few hundred objects a run (reclaimed
    once the collector is back, at the end of ``run``). Reference counting frees
    everything else as usual, and nothing the engine computes depends on the collector.
    """
    enabled = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if enabled:
            gc.enable()


@dataclass
class RunResult:
    """A finished run: its id, its tables (the store's schema) and its summary row."""

    run_id: str
    tables: dict[str, pa.Table]
    summary: dict[str, Any]


class Simulation:
    """One run: the SimPy environment and its parts, composed in dependency order.

    Each part receives what it reads and where it emits (docs/model.md §11 for the
    streams); none of them sees this object. The behaviour and the game are the plug-ins
    named by the configuration keys ``behaviour`` and ``game``.
    """

    def __init__(self, config: Config, seed: int) -> None:
        self.config = config
        self.seed = seed
        self.env = simpy.Environment()
        self.streams = Streams(seed, config.n_robots)
        self.arena = Arena.from_config(config)
        self.clock = StepClock(config.tau_c)
        self.ctx = RunContext(config, seed, self.clock, self.streams, self.arena)
        self.records = RunRecords(
            keep_trajectories=config.record_trajectories or config.record_contacts,
            write_segments=config.record_trajectories,
        )
        # cells of the neighbour index: the widest range a query asks for (speaking and
        # nest reads: d_comm; avoidance: its reach over a scan), plus a period's travel
        speed = config.world.speed  # v, times k under arena_scale: similar
        cell = max(config.d_comm, config.avoid_distance + 2.0 * speed * SCAN_S, 0.05)
        self.swarm = Swarm(config.n_robots, trajectory_log=self.records.trajectory_log,
                           index_cell=cell + speed * INDEX_PERIOD_S,
                           index_period=INDEX_PERIOD_S)
        self.commitments = Commitments(self.swarm.state)
        self.game = GAMES.get(config.game)(self.ctx, self.swarm, self.commitments, self)
        self.nest = NestCommunication(self.ctx, self.env, self.swarm, self.commitments,
                                      self.records.message)
        self.sources = Sources(self.ctx, self.env)
        self.behaviour = BEHAVIOURS.get(config.behaviour)(
            self.ctx, self.env, self.swarm, self.commitments, self.nest, self.game,
            self.sources)
        self.sources.listeners.append(self.game.on_sources_changed)
        self.failures = Failures(self.ctx, self.env, config.n_robots)
        self.failures.listeners += [self.behaviour.fail, self.game.on_robot_failure]
        self.speaking = Speaking(self.ctx, self.env, self.swarm, self.game, self)
        self.avoidance = Avoidance(self.ctx, self.env, self.swarm, self.behaviour)
        self.stopped = self.env.event()
        self.t_converged: float | None = None
        self.started = False

    # ------------------------------------------------------------------ lifecycle
    def place_robots(self):
        """Uniform positions in the starting square around the nest, uniform headings."""
        cfg = self.config
        rng = self.streams.placement
        half = cfg.world.start_square / 2.0
        n = cfg.n_robots
        x = self.arena.centres[0, 0] + rng.uniform(-half, half, n)
        y = self.arena.centres[0, 1] + rng.uniform(-half, half, n)
        h = rng.uniform(-math.pi, math.pi, n)
        if cfg.avoidance:
            # with bodies, no two robots overlap: redraw a robot too close to an earlier
            # one (the avoidance distance itself cannot be kept: 50 discs of 0.1 m do not
            # fit at random in the 0.8 m square)
            min_d2 = (2.0 * cfg.body_radius) ** 2
            for r in range(n):
                for _ in range(10_000):
                    d2 = (x[:r] - x[r]) ** 2 + (y[:r] - y[r]) ** 2
                    if not (d2 < min_d2).any():
                        break
                    x[r] = self.arena.centres[0, 0] + rng.uniform(-half, half)
                    y[r] = self.arena.centres[0, 1] + rng.uniform(-half, half)
                else:
                    raise ValueError("start_square: too small to place the robots apart")
        return x, y, h

    def stop(self) -> None:
        """End the run now (t_max, or convergence with stop_at_convergence)."""
        if not self.stopped.triggered:
            self.stopped.succeed()

    def on_converged(self, t: float) -> None:
        """The language converged at ``t`` (called once by the speaking process)."""
        if self.t_converged is None:
            self.t_converged = t
            if self.config.stop_at_convergence:
                self.stop()

    def _timer(self):
        yield self.env.timeout(self.config.t_max)
        self.stop()

    def _snapshots(self):
        every = self.config.snapshot_every_s
        k = 0
        while True:
            t = k * every
            yield self.env.timeout(max(0.0, t - self.env.now))
            self.take_snapshot(t)
            k += 1

    def take_snapshot(self, t: float) -> None:
        extra = self.game.snapshot(t)
        n_sources = self.arena.n_sources
        if n_sources > 2 or self.sources.changes:  # docs/model.md §16: per-source columns
            extra["n_by_source"] = self.swarm.counts_by_state(n_sources)[1:].tolist()
            extra["present_sources"] = [bool(p) for p in self.arena.present[1:]]
        if self.sources.capacity != math.inf:
            extra["stock_by_source"] = self.sources.levels(t)
        if self.failures.active:
            extra["n_failed"] = int((~self.swarm.working).sum())
        # the populations (``Swarm.counts``), and where the robots are (docs/model.md
        # §1.1: the scaled arena's crowding; ``Arena.area_of``), in one compiled pass
        swarm, arena = self.swarm, self.arena
        n0, n1, n2, failed, in_nest, in_sources = swarm.census(
            t, arena.centres, arena.radii, arena.present, NEST)
        extra["n_in_nest"] = in_nest
        extra["n_in_sources"] = in_sources
        self.records.snapshot(t, (n0 - failed, n1, n2), extra)

    def start(self) -> None:
        """Place the robots and start every process (once)."""
        if self.started:
            return
        self.started = True
        x, y, h = self.place_robots()
        self.initial_poses = (x, y, h)
        self.behaviour.start(x, y, h)
        self.initial_state = self.swarm.state.copy()  # locked populations start committed
        self.nest.start()
        self.speaking.start()
        self.avoidance.start()
        self.sources.start()
        self.failures.start()
        self.env.process(self._timer())
        self.env.process(self._snapshots())

    @property
    def finished(self) -> bool:
        return self.stopped.triggered

    def run(self, until: float | None = None) -> float:
        """Simulate to the end (``t_max`` or convergence), or only up to ``until``;
        returns the simulated time reached. Calls with growing ``until`` go on where the
        last one stopped (a test or a live view looking midway); the records are complete
        once the run has ended."""
        with collector_paused():
            self.start()
            if not self.finished:
                if until is None:
                    self.env.run(until=self.stopped)
                elif until > self.env.now:
                    limit = self.env.timeout(until - self.env.now)
                    self.env.run(until=self.env.any_of([self.stopped, limit]))
                if self.finished:
                    self._finish()
        return self.env.now

    def tables(self, run_id: str, summary: dict[str, Any]) -> dict[str, pa.Table]:
        """Every table of the finished run (the store's schema)."""
        cfg = self.config
        records = self.records
        for name, columns in self.game.tables().items():
            records.add_table(name, columns)
        if self.game.speaks:
            records.add_table("games", self.speaking.table())
        if cfg.record_contacts:
            records.add_table("contacts", contacts_table(
                records.trajectory_log, self.commitments.events, cfg.n_robots, self.t_end,
                cfg.d_comm, cfg.world.speed, self.arena.radius, self.initial_state))
        return records.tables(run_id, summary, self.sources.history, self.commitments.events)

    def tables_so_far(self, run_id: str, summary: dict[str, Any],
                      since: float = 0.0) -> dict[str, pa.Table]:
        """The tables of the run up to the simulated time reached (``self.env.now``),
        without ending it or changing anything: every robot's executed segments (the
        trajectory log, and each current plan cut at now), the words, games, commitments
        and snapshots so far; ``summary`` is the runs row so far. Once the run has ended
        they are its tables (less the contacts, which are found over the whole run).

        ``since``: rows of segments ending before it may be left out (a live view asks for
        what is new; the segments it keeps are exactly those of the whole table)."""
        if not self.started:
            raise RuntimeError("the run has not started: advance it with run(until=...)")
        now = self.env.now
        records = copy.copy(self.records)  # shallow: the copy's new fields are its own
        records.tables_extra = dict(self.records.tables_extra)
        log = self.records.trajectory_log
        if log is not None:
            plans = self.swarm.plans
            current = [(r, int(self.swarm.plan_state[r]), cut(seg, now))
                       for r, seg in enumerate(plans) if seg is not None and seg[0, T0] < now]
            records.trajectory_log = [e for e in [*log, *current] if e[2][-1, T1] >= since]
        for name, columns in self.game.tables().items():
            records.tables_extra[name] = columns
        if self.game.speaks:
            records.tables_extra["games"] = self.speaking.table()
        empty = not records.snapshot_rows  # before the first step: no snapshot yet
        if empty:  # (a placeholder row, dropped below, for the table's columns)
            records.snapshot_rows, records.snapshot_extra = [(now, 0, 0, 0)], {}
        out = records.tables(run_id, summary, self.sources.history, self.commitments.events)
        if empty:
            out["snapshots"] = out["snapshots"].slice(0, 0)
        return out

    def _finish(self) -> None:
        t_end = self.env.now
        self.t_end = t_end
        # SimPy numbers every scheduled event; the next number is how many there were,
        # and the speaking steps taken without one count as the events they replace
        self.n_events = next(self.env._eid) + self.speaking.inline_steps
        last = self.records.snapshot_rows[-1][0] if self.records.snapshot_rows else -1.0
        if last < t_end:
            self.take_snapshot(t_end)
        self.swarm.flush(t_end)


def run(config: Config, seed: int, experiment: str = "adhoc",
        swept: tuple[str, ...] = ()) -> RunResult:
    """Simulate one run and return its records as Arrow tables."""
    started = started_now()
    wall = time.perf_counter()
    with collector_paused():
        sim = Simulation(config, seed)
        sim.run()
        return result_of(sim, experiment, swept, started, time.perf_counter() - wall)


def result_of(sim: Simulation, experiment: str = "adhoc", swept: tuple[str, ...] = (),
              started=None, wall_s: float | None = None) -> RunResult:
    """The records of a finished simulation (its summary row and every table)."""
    from abm.config import run_id as make_run_id

    config = sim.config
    rid = make_run_id(experiment, config, sim.seed)
    n_u, n_a, n_b = sim.swarm.counts()
    summary = {
        "run_id": rid,
        "experiment": experiment,
        "seed": sim.seed,
        "status": "ok",
        "error": None,
        "code_version": CODE_VERSION,
        **provenance(),
        "started_at": started if started is not None else started_now(),
        "swept": ",".join(swept),
        "t_end": sim.t_end,
        "wall_s": wall_s,
        "n_events": sim.n_events,
        "n_a_end": n_a,
        "n_b_end": n_b,
        "n_u_end": n_u,
        "game_kind": sim.game.kind,
        **sim.game.summary(),
        "config": config.to_dict(),
    }
    return RunResult(rid, sim.tables(rid, summary), summary)
