"""The robots' foraging state machine (docs/model.md §3, §4) as one SimPy process per robot.

A robot's process computes a plan (closed-form segments) and the decision points on it,
and sleeps until the next decision: homing start, discovery (cut at the exact instant of
the source-edge crossing), a source entry the language game wants to hear of, a nest
arrival, the end of a walk batch, abandonment. A committed robot's plan is a chain of
rounds of the exploitation loop (source visit, then nest visit) up to its next nest visit
with a read: nothing is decided at the source. Nothing happens between decisions, so a
robot costs one event per decision, not one per control step. A change from outside (a
commitment changed by per-step nest messages, or a collision-avoidance manoeuvre)
re-plans the robot through a SimPy interrupt carrying a typed cause: the interrupted
wait is dropped, so no stale decision can ever act.

Reads: the context, the swarm, the nest's reading scheme, the game's interest in source
entries. Emits: plans (to the swarm), commitment changes (through ``Commitments``).
Registered as the behaviour ``foraging``; another behaviour is a subclass or a new class
registered in ``abm.registry.BEHAVIOURS`` (docs/extending.md).
"""

from __future__ import annotations

import math
from bisect import bisect_right
from collections.abc import Callable
from dataclasses import dataclass, field
from enum import IntEnum

import numpy as np
import simpy

from abm import compiled, motion
from abm.commitments import Commitments
from abm.compiled import (
    ROUND_EX,
    ROUND_EY,
    ROUND_OUT_T1,
    ROUND_SX,
    ROUND_SY,
    ROUND_T0,
    ROUND_TE,
)
from abm.context import (
    Avoid,
    CommitmentChanged,
    CommitmentEvent,
    Failed,
    ReplanCause,
    RunContext,
    SourcesChanged,
)
from abm.environment import Sources
from abm.games.base import LanguageGame
from abm.interactions import NestCommunication
from abm.motion import KIND, NEST, ROTATE, SOURCE_A, SOURCE_B, T0, T1, VX, VY, X0, Y0
from abm.registry import BEHAVIOURS
from abm.swarm import BRUTE_FORCE_N, UNCOMMITTED, Swarm


class Decision(IntEnum):
    """What a robot decides at a decision point of its plan."""

    CONTINUE = 0      # end of a walk batch: walk on
    HOMING = 1        # an explorer starts homing
    DISCOVERY = 2     # an uncommitted robot enters a source
    SOURCE_ENTRY = 3  # a committed robot enters its source (for the game)
    NEST_ARRIVAL = 4  # end of a nest visit
    ABANDON = 5       # a committed robot abandons its source
    START_LOOP = 6    # locked committed: the loop starts after warm-up
    RESUME = 7        # end of an avoidance manoeuvre
    SOURCE_VISIT = 8  # a committed robot reaches its source point (sources that change)


# what a robot is doing, so that it can resume after a collision-avoidance manoeuvre
WALKING, HOMING_TRIP, LOOP, TO_NEST = range(4)
WALK_BATCH = 48  # random-walk steps drawn at once (96 segments; a plan holds 127)
_NO_PAUSES = np.empty(0)  # compiled.go_via without pauses
MAX_PLAN_ROWS = 124  # a chained loop plan stays below PLAN_SLOTS (4 or 5 rows per round)
LOOP_ROUNDS = (MAX_PLAN_ROWS - 1) // 4  # the most rounds of 4 rows (no pauses) in one plan
_NO_READS = np.zeros(2, dtype=np.int64)  # (the state of no nest stream)

DecisionPoint = tuple[float, Decision, object]
_KEEPS_PLAN = frozenset({Decision.SOURCE_ENTRY, Decision.SOURCE_VISIT})  # may go on


@dataclass
class Plan:
    """Segments and the time-ordered decision points on them."""

    segments: np.ndarray  # (n, motion.N_COLUMNS)
    decisions: list[DecisionPoint] = field(default_factory=list)


@BEHAVIOURS.register("foraging")
class Foraging:
    """Behaviour of every robot: exploration, homing, exploitation, decisions."""

    COMPILED_ROUNDS = True  # False: every loop plan in Python (the tests' reference)
    COMPILED_ARRIVALS = True  # False: nest arrivals through the Python handlers

    def __init__(self, ctx: RunContext, env: simpy.Environment, swarm: Swarm,
                 commitments: Commitments, nest: NestCommunication,
                 game: LanguageGame, sources: Sources) -> None:
        cfg = ctx.config
        self.ctx = ctx
        self.cfg = cfg
        self.env = env
        self.swarm = swarm
        self.commitments = commitments
        self.nest = nest
        self.game = game
        self.sources = sources
        self.arena = ctx.arena
        self.noise = cfg.area_detection_noise
        self.clock = ctx.clock
        self.v = cfg.world.speed  # v, times k under arena_scale: similar (§1.1)
        self.omega = cfg.omega
        streams = ctx.streams
        self.walk_rng = streams.walk
        self.target_u = streams.target
        self.visit_point = streams.visit_point
        self.homing_u = streams.homing
        self.abandonment_u = streams.abandonment
        self.avoidance_u = streams.avoidance
        self.dwell_u = streams.dwell
        self.visit_where_avoided = cfg.avoidance and cfg.avoid_visit == "end"
        self.sensing_u = streams.sensing
        # per-step probability that a pause at the nest point ends (0: no pause)
        self.dwell_p = min(1.0, cfg.tau_c / cfg.nest_dwell_s) if cfg.nest_dwell_s > 0 else 0.0
        n = cfg.n_robots
        self.t_home = np.full(n, np.inf)      # when an explorer starts homing
        self.t_abandon = np.full(n, np.inf)   # when a committed robot abandons
        self.activity = np.full(n, WALKING)
        self.loop_plans: list[np.ndarray | None] = [None] * n  # the current loop plan
        # per robot with a chained loop plan: each round's start time and the positions of
        # its target-point streams after the round's draws (see _release_unused)
        self.loop_rounds: list[tuple[list[float], list[tuple[int, int, int]]] | None] = (
            [None] * n)
        self.n_decisions = 0
        self.processes: list[simpy.Process] = []
        self.discovery_allowed = cfg.locked == "none"
        self.depth_visits = cfg.visit == "depth"
        # loop plans in one compiled call (compiled.loop_rounds) where it covers the options
        self.compiled_rounds = self.COMPILED_ROUNDS and not self.depth_visits and not (
            self.dwell_p > 0.0)
        self._rounds = np.empty((LOOP_ROUNDS, 7))  # (its per-round output)
        self.compiled_arrivals = False  # (decided at the start: see start)
        self.source_entry_hook = game.on_source_entry if game.wants_source_entries else None
        self.handlers: dict[Decision, Callable] = {
            Decision.CONTINUE: self._on_continue,
            Decision.HOMING: self._on_homing,
            Decision.START_LOOP: self._on_start_loop,
            Decision.DISCOVERY: self._on_discovery,
            Decision.SOURCE_ENTRY: self._on_source_entry,
            Decision.NEST_ARRIVAL: self._on_nest_arrival,
            Decision.ABANDON: self._on_abandon,
            Decision.RESUME: self._on_resume,
            Decision.SOURCE_VISIT: self._on_source_visit,
        }
        commitments.subscribe(self._on_commitment)
        sources.listeners.append(self._on_sources_changed)

    # ------------------------------------------------------------------ processes
    def start(self, x: np.ndarray, y: np.ndarray, h: np.ndarray) -> None:
        cfg, swarm = self.cfg, self.swarm
        # a nest arrival in one compiled call (compiled.nest_arrival) where it covers the
        # options: no index, no plan listener (avoidance), no trajectory log, per_visit
        self.compiled_arrivals = (
            self.compiled_rounds and self.COMPILED_ARRIVALS and self.nest.COMPILED_READS
            and swarm.n <= BRUTE_FORCE_N and not swarm.plan_listeners
            and swarm.trajectory_log is None and cfg.interaction == "per_visit")
        if cfg.locked == "committed":  # docs/model.md §8: populations fixed from the start
            self.swarm.state[:] = np.where(np.arange(cfg.n_robots) < cfg.locked_p,
                                           SOURCE_A, SOURCE_B)
            self.swarm.plan_state[:] = self.swarm.state
        for r in range(self.cfg.n_robots):
            self.processes.append(self.env.process(self.life(r, x[r], y[r], h[r])))

    def life(self, r: int, x: float, y: float, h: float):
        """The process of robot ``r``: sleep until each decision, handle it, re-plan."""
        env = self.env
        plan = self.initial_plan(r, x, y, h)
        i = 0
        while True:
            if i >= len(plan.decisions):
                raise RuntimeError(f"robot {r}: plan without a final decision")
            t, kind, data = plan.decisions[i]
            if t < env.now - 1e-9:
                raise RuntimeError(f"robot {r}: decision {kind.name.lower()} at {t} is in "
                                   f"the past ({env.now})")
            try:
                yield env.timeout(max(0.0, t - env.now))
            except simpy.Interrupt as interrupt:
                self._release_unused(r, env.now)
                cause = interrupt.cause
                if isinstance(cause, Failed):
                    self._stop(r, env.now)
                    return
                if isinstance(cause, Avoid):
                    plan, i = self.avoid(r, cause.other), 0
                elif isinstance(cause, SourcesChanged):
                    plan, i = self._install(r, self.resume(r, env.now, *self.swarm.pose(
                        r, env.now)), env.now), 0
                else:
                    plan, i = self.replan_after_change(r), 0
                continue
            self.n_decisions += 1
            new_plan = self.decide(r, kind, t, data)
            if new_plan is None:
                i += 1
            else:
                plan, i = new_plan, 0

    def replan(self, robot: int, cause: ReplanCause) -> None:
        """A change from outside robot ``robot``'s process: re-plan it now (a failed
        robot, whose process has ended, has nothing to re-plan)."""
        process = self.processes[robot]
        if process.is_alive:
            process.interrupt(cause)

    def _on_sources_changed(self, t: float) -> None:
        """A source appeared, moved or vanished: explorers re-plan, so that what they may
        discover is the new arena (committed robots find out at their next source visit)."""
        for r in np.flatnonzero((self.swarm.state == UNCOMMITTED) & self.swarm.working):
            self.replan(int(r), SourcesChanged())

    def fail(self, r: int, t: float) -> None:
        """Robot ``r`` stops for good (docs/model.md §16.4)."""
        if self.swarm.state[r] != UNCOMMITTED:
            self.commitments.change(r, UNCOMMITTED, t, "failure")
        self.swarm.working[r] = False
        self.replan(r, Failed())

    def _stop(self, r: int, t: float) -> None:
        """A failed robot's last plan: it stands where it is, for ever."""
        self.swarm.set_plan(r, motion.hold(t, *self.swarm.pose(r, t)), t)

    def _on_commitment(self, event: CommitmentEvent, replan: bool) -> None:
        """Reset the per-state clocks of a robot whose commitment changed."""
        if event.new != UNCOMMITTED and self.cfg.p_alpha > 0:
            self.t_abandon[event.robot] = self.clock.event_time(
                event.t, self.abandonment_u[event.robot].steps(self.cfg.p_alpha))
        else:
            self.t_abandon[event.robot] = math.inf
        if replan:
            self.replan(event.robot, CommitmentChanged())

    # ------------------------------------------------------------------ plans
    def _install(self, r: int, plan: Plan, now: float) -> Plan:
        self.swarm.set_plan(r, plan.segments, now)
        return plan

    def initial_plan(self, r: int, x: float, y: float, h: float) -> Plan:
        cfg = self.cfg
        if self.swarm.state[r] == UNCOMMITTED:
            # the homing clock of the first exploration starts when warm-up ends
            self.t_home[r] = self.homing_time(r, cfg.t_warmup)
        else:
            self.t_home[r] = cfg.t_warmup  # locked committed: the loop starts after warm-up
        return self._install(r, self.walk_plan(r, 0.0, x, y, h, new_trip=False), 0.0)

    def entry(self, run: np.ndarray | tuple, source: int, after: float = -math.inf,
              before: float = math.inf) -> tuple[float, float, float] | None:
        """Where and when straight segment ``run`` (a row, array or tuple) enters ``source``
        in (after, before): (t, x, y), or None."""
        cx, cy, radius = self.arena.discs()[source]
        # plain floats: the same arithmetic, without numpy scalars
        row = run.tolist() if isinstance(run, np.ndarray) else run
        te = motion.segment_entry(row, cx, cy, radius, after=after)
        if not te < before:
            return None
        s = te - row[T0]
        return te, row[X0] + row[VX] * s, row[Y0] + row[VY] * s

    def _discovery(self, r: int, run: np.ndarray, decision: DecisionPoint) -> DecisionPoint:
        """Robot ``r``'s first discovery on straight segment ``run`` before ``decision``."""
        if not self.discovery_allowed:
            return decision
        if self.noise > 0.0:
            return self._noisy_discovery(r, run, decision)
        for source in self.arena.sources():
            hit = self.entry(run, source, after=self.cfg.t_warmup, before=decision[0])
            if hit is not None:
                decision = (hit[0], Decision.DISCOVERY, (source, hit[1], hit[2]))
        return decision

    def _noisy_discovery(self, r: int, run: np.ndarray,
                         decision: DecisionPoint) -> DecisionPoint:
        """Option area_detection_noise: entries in time order, each missed with its
        probability; the first one seen is the discovery."""
        hits = []
        for source in self.arena.sources():
            hit = self.entry(run, source, after=self.cfg.t_warmup, before=decision[0])
            if hit is not None:
                hits.append((hit[0], source, hit[1], hit[2]))
        for te, source, ex, ey in sorted(hits):
            if self.sees(r):
                return (te, Decision.DISCOVERY, (source, ex, ey))
        return decision

    def sees(self, r: int) -> bool:
        """Whether robot ``r`` detects a source it enters (option area_detection_noise)."""
        return self.noise == 0.0 or self.sensing_u[r].next() >= self.noise

    def _watched_entry(self, r: int, run: np.ndarray | tuple, source: int,
                       before: float) -> DecisionPoint | None:
        """A committed robot's entry into its source on ``run``, if the game cares (and
        the robot sees it, option area_detection_noise)."""
        hit = self.entry(run, source, before=before)
        if hit is None or not self.game.watches_entry(r, source, hit[1], hit[2]):
            return None
        if not self.sees(r):
            return None
        return (hit[0], Decision.SOURCE_ENTRY, (source, hit[1], hit[2]))

    def walk_plan(self, r: int, t: float, x: float, y: float, h: float, new_trip: bool) -> Plan:
        """A batch of correlated-random-walk steps, cut at the first decision on it.

        During warm-up the walk is blind: no homing, no discovery. A new exploration trip
        starts by turning to a uniformly random heading.
        """
        cfg = self.cfg
        rng = self.walk_rng[r]
        turns = motion.wrapped_cauchy(rng.random(WALK_BATCH), cfg.crw_rho)
        runs = motion.run_durations(rng, WALK_BATCH, cfg.crw_sigma, cfg.crw_alpha)
        if new_trip:
            heading = math.pi * (2.0 * self.target_u[r].next() - 1.0)
            turns[0] = motion.wrap_float(heading - h)
        seg = motion.walk(t, x, y, h, turns, runs, self.v, self.omega)
        t_end = float(seg[-1, T1])
        decision: DecisionPoint = (t_end, Decision.CONTINUE, None)
        if self.t_home[r] < t_end:
            uncommitted = self.swarm.state[r] == UNCOMMITTED
            # a homing time that passed during an avoidance manoeuvre acts at once
            decision = (max(float(self.t_home[r]), t),
                        Decision.HOMING if uncommitted else Decision.START_LOOP, None)
        if (self.discovery_allowed and self.swarm.state[r] == UNCOMMITTED
                and decision[0] > cfg.t_warmup):
            after = cfg.t_warmup
            while True:
                entry = motion.first_entry(seg, self.arena, self.arena.sources(),
                                           after=after, before=decision[0])
                if entry is None or not entry[0] < decision[0]:
                    break
                if self.sees(r):  # (option area_detection_noise: missed, look further)
                    decision = (entry[0], Decision.DISCOVERY, entry[1:])
                    break
                after = entry[0]
        decision = self._cap_abandonment(r, decision)
        if decision[0] < t_end:
            seg = motion.cut(seg, decision[0])
        self.activity[r] = WALKING
        return Plan(seg, [decision])

    def homing_plan(self, r: int, t: float, x: float, y: float, h: float) -> Plan:
        """An explorer turns towards a target point in the nest and goes straight to it;
        crossing a source on the way is a discovery."""
        tx, ty = self.target_point(r, NEST, x, y)
        seg = motion.go_to(t, x, y, h, tx, ty, self.v, self.omega)
        run = seg[1]
        arrival = float(run[T1])
        decision = self._discovery(
            r, run, (arrival, Decision.NEST_ARRIVAL, self.nest.will_read(r, arrival)))
        if decision[0] < run[T1]:
            seg = motion.cut(seg, decision[0])
        self.activity[r] = HOMING_TRIP
        return Plan(seg, [decision])

    def loop_plan(self, r: int, t: float, x: float, y: float, h: float) -> Plan:
        """Rounds of the exploitation loop: a target point in the robot's source (a source
        visit), then one in the nest (a nest visit, with a pause there under option
        ``nest_dwell_s``). A nest visit without a read changes nothing, so rounds are
        chained until the first visit with a read (or the plan is full): that visit's end
        is the next decision."""
        source = int(self.swarm.state[r])
        if self.compiled_rounds:
            return self._compiled_loop_plan(r, t, x, y, h, source)
        points: list[tuple[float, float]] = []
        pauses: list[float] | None = [] if self.dwell_p > 0.0 else None
        drawn: list[tuple[int, int, int]] = []
        per_round = 5 if pauses is not None else 4
        visit_point, target_u = self.visit_point[r], self.target_u[r]
        dwell_u = self.dwell_u[r] if pauses is not None else None
        read_draw = self.nest.read_draws(r, t)  # (nest.will_read(r, t) for each round)
        p_read = self.cfg.p_read
        target_point = self.target_point
        if not self.depth_visits:  # target_point's uniform points, without the calls
            discs = self.arena.discs()
            (scx, scy, s_r), (ncx, ncy, n_r) = discs[source], discs[NEST]
            uniform = visit_point.next
        qx, qy = x, y  # the waypoint before
        pxs: list[float] = []
        pys: list[float] = []
        dists: list[float] = []  # each leg's length (math.hypot's, as go_via_rows has it)
        hypot = math.hypot
        reads = False
        while not reads and per_round * (len(points) // 2 + 1) < MAX_PLAN_ROWS:
            if self.depth_visits:
                sx, sy = target_point(r, source, qx, qy)
                nx, ny = target_point(r, NEST, sx, sy)
            else:
                dx, dy = uniform()
                sx, sy = scx + s_r * dx, scy + s_r * dy
                dx, dy = uniform()
                nx, ny = ncx + n_r * dx, ncy + n_r * dy
            points += [(sx, sy), (nx, ny)]
            pxs += [sx, nx]
            pys += [sy, ny]
            dists += [hypot(sx - qx, sy - qy), hypot(nx - sx, ny - sy)]
            if pauses is not None:
                pauses += [0.0, self.dwell_time(r)]
            drawn.append((visit_point.tell(), target_u.tell(),
                          dwell_u.tell() if dwell_u is not None else 0))
            qx, qy = nx, ny
            reads = read_draw is not None and read_draw() < p_read  # (after warm-up)
        # motion.go_via's segments, in one compiled loop
        seg = compiled.go_via(t, x, y, h, np.array(pxs), np.array(pys), np.array(dists),
                              _NO_PAUSES if pauses is None else np.array(pauses),
                              self.v, self.omega)
        self.loop_rounds[r] = (seg[0::per_round, T0].tolist(), drawn)
        decisions = []
        if self.source_entry_hook is not None:  # _watched_entry of every outward run
            cx, cy, radius = self.arena.discs()[source]
            te, ex, ey = compiled.segment_entries(seg, 1, per_round, cx, cy, radius,
                                                  -math.inf, motion.EDGE_EPS_S)
            watches = self.game.watches_entry
            for te_k, x_k, y_k in zip(te.tolist(), ex.tolist(), ey.tolist(), strict=True):
                if te_k < math.inf and watches(r, source, x_k, y_k) and self.sees(r):
                    decisions.append((te_k, Decision.SOURCE_ENTRY, (source, x_k, y_k)))
        if self.sources.checked:  # each source visit finds the source there, or not
            for k, end in enumerate(seg[1::per_round, T1].tolist()):  # the outward runs
                decisions.append((end, Decision.SOURCE_VISIT, (source, *points[2 * k])))
            decisions.sort(key=lambda d: d[0])
        return self._loop_arrival(r, seg, decisions, reads)

    def _loop_arrival(self, r: int, seg: np.ndarray, decisions: list[DecisionPoint],
                      reads: bool) -> Plan:
        """A chained loop plan's end: the nest arrival of its last round (or the
        abandonment before it)."""
        arrival = self._cap_abandonment(r, (float(seg[-1, T1]), Decision.NEST_ARRIVAL, reads))
        decisions = [d for d in decisions if d[0] < arrival[0]]
        decisions.append(arrival)
        if arrival[0] < seg[-1, T1]:
            seg = motion.cut(seg, arrival[0])
        self.activity[r] = LOOP
        self.loop_plans[r] = seg
        return Plan(seg, decisions)

    def _compiled_nest_arrival(self, r: int, t: float, reads: bool) -> Plan:
        """``_on_nest_arrival`` in one compiled call (``compiled.nest_arrival``): the pose,
        the read, and a committed robot's next loop plan, installed. Python then records
        the read, and builds the plan's decisions as ``_compiled_loop_plan`` does; a read
        that recruits or inhibits, or an uncommitted robot, goes on as in
        ``_on_nest_arrival``. The same draws, plans and records (the tests compare)."""
        nest, swarm, cfg = self.nest, self.swarm, self.cfg
        points, u = self.visit_point[r], nest.nest_u[r]
        points.ahead(2 * LOOP_ROUNDS)
        u.ahead(3 + LOOP_ROUNDS)
        if reads:
            swarm._since(t)
            mine = int(swarm.state[r])
        target_at = self.target_u[r].tell()
        visit_at = points.tell()
        now = self.env.now
        x, y, h, code, sender, sx, sy, seg, k, plan_reads, t_end, abandons = (
            compiled.nest_arrival(
                swarm.P, swarm.ends, swarm._cur, swarm._at, swarm._len, swarm.plan_state,
                swarm.generation, swarm.state, swarm.working, self.t_abandon, swarm._rows,
                r, t, now, reads, nest.d2, nest.nest_x, nest.nest_y, nest.r_nest2,
                cfg.sender_anywhere, u.buf, u.state, nest.loss, cfg.p_rho, cfg.p_sigma,
                UNCOMMITTED, self.arena.disc_array(), points.xs, points.ys, points.state,
                cfg.p_read if nest.read_draws(r, t) is not None else -1.0, LOOP_ROUNDS,
                self.v, self.omega, motion.EDGE_EPS_S, float(ROTATE), self._rounds))
        if code > compiled.READ_LOST:
            nest.record_read(r, t, code, sender, mine, sx, sy)
        if not len(seg):  # (no plan made: as _on_nest_arrival goes on)
            return self._install(r, self.after_nest_visit(r, t, x, y, h), t)
        swarm.plans[r] = seg
        source = int(swarm.state[r])
        rounds = self._keep_rounds(r, k, visit_at, target_at)
        decisions = [d for d in self._round_decisions(r, source, k, rounds) if d[0] < t_end]
        decisions.append((t_end, Decision.ABANDON, None) if abandons
                         else (t_end, Decision.NEST_ARRIVAL, plan_reads))
        self.activity[r] = LOOP
        self.loop_plans[r] = seg
        return Plan(seg, decisions)

    def _keep_rounds(self, r: int, k: int, visit_at: int, target_at: int) -> list[list[float]]:
        """A compiled loop plan's ``k`` rounds (``_rounds``' rows), and what
        ``_release_unused`` needs of them: each round's start and the visit-point and
        target streams' positions after its draws (two points a round, no target draw)."""
        rounds = self._rounds[:k].tolist()
        self.loop_rounds[r] = ([row[ROUND_T0] for row in rounds],
                               [(visit_at + 2 * q, target_at, 0) for q in range(1, k + 1)])
        return rounds

    def _round_decisions(self, r: int, source: int, k: int,
                         rounds: list[list[float]]) -> list[DecisionPoint]:
        """The decisions on a compiled loop plan's ``k`` rounds before its end: the
        watched entries into the source and the source visits checked."""
        decisions = []
        if self.source_entry_hook is not None:  # _watched_entry of every outward run
            watched = self.game.watches_entries(r, source,
                                                self._rounds[:k, ROUND_TE:ROUND_EY + 1])
            for row, watches in zip(rounds, watched, strict=True):
                if watches and self.sees(r):
                    decisions.append((row[ROUND_TE], Decision.SOURCE_ENTRY,
                                      (source, row[ROUND_EX], row[ROUND_EY])))
        if self.sources.checked:  # each source visit finds the source there, or not
            for row in rounds:
                decisions.append((row[ROUND_OUT_T1], Decision.SOURCE_VISIT,
                                  (source, row[ROUND_SX], row[ROUND_SY])))
            decisions.sort(key=lambda d: d[0])
        return decisions

    def _compiled_loop_plan(self, r: int, t: float, x: float, y: float, h: float,
                            source: int) -> Plan:
        """``loop_plan`` under uniform visit points and no pauses, its rounds drawn and
        turned into segments in one compiled call (``compiled.loop_rounds``): the same
        draws, rows and decisions (the tests compare the two)."""
        points, reads_u = self.visit_point[r], None
        points.ahead(2 * LOOP_ROUNDS)
        if self.nest.read_draws(r, t) is not None:
            reads_u = self.nest.nest_u[r]
            reads_u.ahead(LOOP_ROUNDS)
        target_at = self.target_u[r].tell()
        visit_at = points.tell()
        seg, k, reads = compiled.loop_rounds(
            t, x, y, h, self.arena.disc_array(), source, points.xs, points.ys, points.state,
            _NO_PAUSES if reads_u is None else reads_u.buf,  # (empty: no read draws)
            _NO_READS if reads_u is None else reads_u.state,
            self.cfg.p_read if reads_u is not None else -1.0, LOOP_ROUNDS, self.v,
            self.omega, motion.EDGE_EPS_S, self._rounds)
        rounds = self._keep_rounds(r, k, visit_at, target_at)
        return self._loop_arrival(r, seg, self._round_decisions(r, source, k, rounds), reads)

    def dwell_time(self, r: int) -> float:
        """A committed robot's pause at its nest point (option ``nest_dwell_s``): a
        geometric number of control steps with mean nest_dwell_s (docs/model.md §12.1)."""
        return self.dwell_u[r].steps(self.dwell_p) * self.cfg.tau_c

    def nest_plan(self, r: int, t: float, x: float, y: float, h: float) -> Plan:
        """A committed robot's return leg alone: to a target point in the nest."""
        tx, ty = self.target_point(r, NEST, x, y)
        seg = motion.go_to(t, x, y, h, tx, ty, self.v, self.omega)
        reads = self.nest.will_read(r, float(seg[-1, T1]))
        arrival = self._cap_abandonment(r, (float(seg[-1, T1]), Decision.NEST_ARRIVAL, reads))
        if arrival[0] < seg[-1, T1]:
            seg = motion.cut(seg, arrival[0])
        self.activity[r] = TO_NEST
        return Plan(seg, [arrival])

    # ------------------------------------------------------------------ avoidance
    def avoid(self, r: int, other: int) -> Plan:
        """Turn away from ``other`` (a heading at a random angle in [pi/2, pi] from the
        direction to it, on a random side), then go straight for ``avoid_straight_s``;
        a source crossed on the way counts as usual (docs/model.md §2.6)."""
        t = self.env.now
        x, y, h = self.swarm.pose(r, t)
        ox, oy, _ = self.swarm.pose(other, t)
        u = self.avoidance_u[r]
        bearing = math.atan2(oy - y, ox - x)
        side = 1.0 if u.next() < 0.5 else -1.0
        heading = bearing + side * (0.5 * math.pi + 0.5 * math.pi * u.next())
        turn = motion.wrap_float(heading - h)
        seg = motion.turn_run(t, x, y, h, turn, self.cfg.avoid_straight_s, self.v, self.omega)
        decision: DecisionPoint = (float(seg[-1, T1]), Decision.RESUME, None)
        run = seg[1]
        decisions = []
        state = int(self.swarm.state[r])
        if state != UNCOMMITTED and self.source_entry_hook is not None:
            entry = self._watched_entry(r, run, state, before=decision[0])
            if entry is not None:
                decisions.append(entry)
        if state == UNCOMMITTED:
            decision = self._discovery(r, run, decision)
        if decision[0] < seg[-1, T1]:
            seg = motion.cut(seg, decision[0])
        return self._install(r, Plan(seg, [*decisions, decision]), t)

    def resume(self, r: int, t: float, x: float, y: float, h: float) -> Plan:
        """Go on with what the robot was doing before an avoidance manoeuvre (option
        ``avoid_visit: end``: a robot the manoeuvre left inside the area it was heading for
        makes its visit there)."""
        activity = self.activity[r]
        if self.visit_where_avoided and activity != WALKING:
            plan = self._visit_here(r, t, x, y, h, activity)
            if plan is not None:
                return plan
        if activity == WALKING:
            return self.walk_plan(r, t, x, y, h, new_trip=False)
        if activity == HOMING_TRIP:
            return self.homing_plan(r, t, x, y, h)
        if activity == LOOP and self._outward(r, t):
            return self.loop_plan(r, t, x, y, h)
        return self.nest_plan(r, t, x, y, h)

    def _visit_here(self, r: int, t: float, x: float, y: float, h: float,
                    activity: int) -> Plan | None:
        """Option ``avoid_visit: end`` (docs/model.md §2.6): the visit of a robot inside the
        area it was heading for ends where it is, as at its target point: a nest visit (a
        read with probability ``p_read``, then what follows the visit) or, heading for its
        source, a source visit (a unit taken when sources hold stock), then the way back.
        None: the robot is not inside that area."""
        outward = activity == LOOP and self._outward(r, t)
        area = int(self.swarm.state[r]) if outward else NEST
        cx, cy, radius = self.arena.discs()[area]
        if (x - cx) ** 2 + (y - cy) ** 2 >= radius * radius:
            return None
        if not outward:
            self.nest.visit_end(r, t, self.nest.will_read(r, t))
            return self.after_nest_visit(r, t, x, y, h)
        if self.sources.checked and not self.sources.take(area, t, x, y):
            self.commitments.change(r, UNCOMMITTED, t, "depletion")
            return self.start_exploring(r, t, x, y, h)
        return self.nest_plan(r, t, x, y, h)

    def _outward(self, r: int, t: float) -> bool:
        """Whether, at ``t``, robot ``r``'s loop plan had it heading for its source."""
        seg = self.loop_plans[r]
        ends = seg[seg[:, KIND] == motion.STRAIGHT, T1]  # source, nest, source, ...
        k = int(np.searchsorted(ends, t, side="right"))
        return k % 2 == 0 and k < len(ends)

    def _cap_abandonment(self, r: int, decision: DecisionPoint) -> DecisionPoint:
        if self.swarm.state[r] != UNCOMMITTED and self.t_abandon[r] < decision[0]:
            # (an abandonment time that passed during an avoidance manoeuvre acts at once)
            return (max(float(self.t_abandon[r]), self.env.now), Decision.ABANDON, None)
        return decision

    def target_point(self, r: int, area: int, x: float, y: float) -> tuple[float, float]:
        """A target point in ``area`` (docs/model.md §4.5, option ``visit``)."""
        cx, cy, radius = self.arena.discs()[area]
        if self.depth_visits:
            dist = math.hypot(x - cx, y - cy)
            if dist >= radius * (1.0 - 1e-9):
                depth = radius * self.target_u[r].next()  # U[0, R] past the edge
                k = (radius - depth) / dist
                return cx + (x - cx) * k, cy + (y - cy) * k
            # already inside the area: no edge to measure a depth from, draw uniformly
        dx, dy = self.visit_point[r].next()
        return cx + radius * dx, cy + radius * dy

    # ------------------------------------------------------------------ decisions
    def decide(self, r: int, kind: Decision, t: float, data: object) -> Plan | None:
        """Handle a decision of robot ``r`` at time ``t``; returns its new plan, if any."""
        if kind not in _KEEPS_PLAN:  # every other decision replaces the plan
            self._release_unused(r, t)
            if kind is Decision.NEST_ARRIVAL and self.compiled_arrivals:
                return self._compiled_nest_arrival(r, t, data)
        x, y, h = self.swarm.pose(r, t)
        return self.handlers[kind](r, t, x, y, h, data)

    def _release_unused(self, r: int, t: float) -> None:
        """Give back the target points drawn for rounds of a chained loop plan that had not
        started by ``t``, when that plan is replaced: the robot then draws the same points
        whatever the length of its chains (which depends on ``p_read`` through the
        visits with a read), so its motion depends on ``p_read`` only through what it
        reads (docs/model.md §11)."""
        rounds = self.loop_rounds[r]
        if rounds is None:
            return
        self.loop_rounds[r] = None
        starts, drawn = rounds
        used = bisect_right(starts, t)  # (rounds started by t)
        if 0 < used < len(drawn):
            visit, target, dwell = drawn[used - 1]
            self.visit_point[r].seek(visit)
            self.target_u[r].seek(target)
            if self.dwell_p > 0.0:
                self.dwell_u[r].seek(dwell)

    def _on_continue(self, r, t, x, y, h, data) -> Plan:
        return self._install(r, self.walk_plan(r, t, x, y, h, new_trip=False), t)

    def _on_homing(self, r, t, x, y, h, data) -> Plan:
        return self._install(r, self.homing_plan(r, t, x, y, h), t)

    def _on_start_loop(self, r, t, x, y, h, data) -> Plan:
        return self._install(r, self.loop_plan(r, t, x, y, h), t)

    def _on_discovery(self, r, t, x, y, h, data) -> Plan:
        source, ex, ey = data
        if self.source_entry_hook is not None:
            self.source_entry_hook(r, t, source, ex, ey)  # still uncommitted here
        self.commitments.change(r, source, t, "discovery")
        return self._install(r, self.loop_plan(r, t, x, y, h), t)

    def _on_source_entry(self, r, t, x, y, h, data) -> None:
        source, ex, ey = data
        if self.arena.present[source]:  # (a source may vanish while a robot plans on)
            self.source_entry_hook(r, t, source, ex, ey)
        return None

    def _on_source_visit(self, r, t, x, y, h, data) -> Plan | None:
        """A committed robot at its source point takes a unit, or finds the source empty
        or gone and abandons it: it explores from there (docs/model.md §16.2)."""
        source, sx, sy = data
        if self.sources.take(source, t, sx, sy):
            return None
        self._release_unused(r, t)
        self.commitments.change(r, UNCOMMITTED, t, "depletion")
        return self._install(r, self.start_exploring(r, t, x, y, h), t)

    def _on_nest_arrival(self, r, t, x, y, h, data) -> Plan:
        self.nest.visit_end(r, t, data)
        return self._install(r, self.after_nest_visit(r, t, x, y, h), t)

    def _on_abandon(self, r, t, x, y, h, data) -> Plan:
        self.commitments.change(r, UNCOMMITTED, t, "abandonment")
        return self._install(r, self.start_exploring(r, t, x, y, h), t)

    def _on_resume(self, r, t, x, y, h, data) -> Plan:
        return self._install(r, self.resume(r, t, x, y, h), t)

    def after_nest_visit(self, r: int, t: float, x: float, y: float, h: float) -> Plan:
        state = int(self.swarm.state[r])
        if state == UNCOMMITTED:
            return self.start_exploring(r, t, x, y, h)
        return self.loop_plan(r, t, x, y, h)

    def start_exploring(self, r: int, t: float, x: float, y: float, h: float) -> Plan:
        """A new exploration trip: uniformly random heading, fresh homing clock."""
        self.t_home[r] = self.homing_time(r, t)
        return self.walk_plan(r, t, x, y, h, new_trip=True)

    def homing_time(self, r: int, t: float) -> float:
        """When an exploration trip started (or whose clock starts) at ``t`` turns home:
        per-step probability ``p_return``, a geometric number of control steps."""
        return self.clock.event_time(t, self.homing_u[r].steps(self.cfg.p_return))

    def replan_after_change(self, r: int) -> Plan:
        """Re-plan robot ``r`` now, after an external change of its commitment."""
        t = self.env.now
        x, y, h = self.swarm.pose(r, t)
        state = int(self.swarm.state[r])
        if state == UNCOMMITTED:
            plan = self.start_exploring(r, t, x, y, h)  # cross-inhibited: explore from here
        else:
            plan = self.loop_plan(r, t, x, y, h)  # recruited: leave for the source
        return self._install(r, plan, t)
