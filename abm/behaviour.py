"""The robots' foraging state machine (MODEL.md 3, 4) as one SimPy process per robot.

A robot's process computes a plan (closed-form segments) and the decision points on it,
and sleeps until the next decision: homing start, discovery (cut at the exact instant of
the source-edge crossing), a source entry the language game wants to hear of, a nest
arrival, the end of a walk batch, abandonment. A committed robot's plan is one round of
the exploitation loop (source visit, then nest visit): nothing is decided at the source.
Nothing happens between decisions, so a robot costs one event per decision, not one
per control step. An external change (a commitment changed by per-step nest
interactions, or a collision-avoidance manoeuvre) re-plans the robot through a SimPy
interrupt: the interrupted wait is dropped, so no stale decision can ever act.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np
import simpy

from abm import motion
from abm.motion import NEST, SOURCE_A, SOURCE_B, T0, T1, VX, VY, X0, Y0
from abm.swarm import UNCOMMITTED

if TYPE_CHECKING:
    from abm.simulation import Simulation

# decision kinds
(CONTINUE, HOMING, DISCOVERY, SOURCE_ENTRY, NEST_ARRIVAL, ABANDON, START_LOOP,
 RESUME) = range(8)
DECISION_NAMES = ("continue", "homing", "discovery", "source_entry", "nest_arrival",
                  "abandonment", "start_loop", "resume")
# what a robot is doing, so that it can resume after a collision-avoidance manoeuvre
WALKING, HOMING_TRIP, LOOP, TO_NEST = range(4)
WALK_BATCH = 48  # random-walk steps drawn at once (96 segments; a plan holds 127)
MAX_PLAN_ROWS = 124  # a chained loop plan stays below PLAN_SLOTS (4 rows per round)


@dataclass
class Plan:
    """Segments and the time-ordered decision points on them."""

    segments: np.ndarray  # (n, motion.N_COLUMNS)
    decisions: list[tuple[float, int, object]] = field(default_factory=list)


class Foraging:
    """Behaviour of every robot: exploration, homing, exploitation, decisions."""

    def __init__(self, sim: Simulation) -> None:
        self.sim = sim
        cfg = sim.config
        self.cfg = cfg
        self.env = sim.env
        self.swarm = sim.swarm
        self.arena = sim.arena
        self.clock = sim.clock
        self.v = cfg.v
        self.omega = cfg.omega
        self.walk_rng = sim.streams.walk
        self.target_u = sim.streams.target
        self.visit_point = sim.streams.visit_point
        self.centre_xy = [tuple(c) for c in sim.arena.centres.tolist()]
        self.decision_u = sim.streams.decision
        n = cfg.n_robots
        self.t_home = np.full(n, np.inf)      # when an explorer starts homing
        self.t_abandon = np.full(n, np.inf)   # when a committed robot abandons
        self.activity = np.full(n, WALKING)
        self.loop_plans: list[np.ndarray | None] = [None] * n  # the current loop plan
        self.n_decisions = 0
        self.processes: list[simpy.Process] = []
        self.discovery_allowed = cfg.locked == "none"
        self.game = sim.game
        self.source_entry_hook = sim.game.on_source_entry if sim.game.wants_source_entries else None

    # ------------------------------------------------------------------ processes
    def start(self, x: np.ndarray, y: np.ndarray, h: np.ndarray) -> None:
        cfg = self.cfg
        if cfg.locked == "committed":  # MODEL.md 8: populations fixed from the start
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
                raise RuntimeError(f"robot {r}: decision {DECISION_NAMES[kind]} at {t} is in "
                                   f"the past ({env.now})")
            try:
                yield env.timeout(max(0.0, t - env.now))
            except simpy.Interrupt as interrupt:
                cause = interrupt.cause
                if isinstance(cause, tuple) and cause[0] == "avoid":
                    plan, i = self.avoid(r, cause[1]), 0
                else:
                    plan, i = self.replan_after_change(r), 0
                continue
            self.n_decisions += 1
            new_plan = self.decide(r, kind, t, data)
            if new_plan is None:
                i += 1
            else:
                plan, i = new_plan, 0

    def interrupt(self, r: int, cause) -> None:
        """External change for robot ``r`` (its commitment, or ('avoid', other)): re-plan
        it now."""
        self.processes[r].interrupt(cause)

    # ------------------------------------------------------------------ plans
    def _install(self, r: int, plan: Plan, now: float) -> Plan:
        self.swarm.set_plan(r, plan.segments, now)
        self.sim.avoidance.on_new_plan(r, now)
        return plan

    def initial_plan(self, r: int, x: float, y: float, h: float) -> Plan:
        cfg = self.cfg
        if self.swarm.state[r] == UNCOMMITTED:
            # the homing clock of the first exploration starts when warm-up ends
            self.t_home[r] = self._step_event_time(
                cfg.t_warmup, self.decision_u[r].steps(cfg.p_return)
            )
        else:
            self.t_home[r] = cfg.t_warmup  # locked committed: the loop starts after warm-up
        return self._install(r, self.walk_plan(r, 0.0, x, y, h, new_trip=False), 0.0)

    def _step_event_time(self, t: float, k: float) -> float:
        """Time of the ``k``-th control-step boundary after ``t``."""
        if not math.isfinite(k):
            return math.inf
        return self.clock.time_of(self.clock.steps_after(t) + int(k) - 1)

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
            turns[0] = float(motion.wrap_angle(heading - h))
        seg = motion.walk(t, x, y, h, turns, runs, self.v, self.omega)
        t_end = float(seg[-1, T1])
        decision = (t_end, CONTINUE, None)
        if self.t_home[r] < t_end:
            uncommitted = self.swarm.state[r] == UNCOMMITTED
            # a homing time that passed during an avoidance manoeuvre acts at once
            decision = (max(float(self.t_home[r]), t), HOMING if uncommitted else START_LOOP,
                        None)
        if (self.discovery_allowed and self.swarm.state[r] == UNCOMMITTED
                and decision[0] > cfg.t_warmup):
            entry = motion.first_entry(seg, self.arena, (SOURCE_A, SOURCE_B),
                                       after=cfg.t_warmup, before=decision[0])
            if entry is not None and entry[0] < decision[0]:
                decision = (entry[0], DISCOVERY, entry[1:])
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
        decision = (float(run[T1]), NEST_ARRIVAL, self.sim.nest.will_read(r, float(run[T1])))
        if self.discovery_allowed:
            radius = self.arena.radius
            for source in (SOURCE_A, SOURCE_B):
                cx, cy = self.arena.centres[source]
                te = motion.segment_entry(run, cx, cy, radius, after=self.cfg.t_warmup)
                if te < decision[0]:
                    s = te - run[T0]
                    decision = (te, DISCOVERY, (source, float(run[X0] + run[VX] * s),
                                                float(run[Y0] + run[VY] * s)))
        if decision[0] < run[T1]:
            seg = motion.cut(seg, decision[0])
        self.activity[r] = HOMING_TRIP
        return Plan(seg, [decision])

    def loop_plan(self, r: int, t: float, x: float, y: float, h: float) -> Plan:
        """Rounds of the exploitation loop: a target point in the robot's source (a source
        visit), then one in the nest (a nest visit). A nest visit without a read changes
        nothing, so rounds are chained until the first visit with a read (or the plan is
        full): that visit is the next decision."""
        source = int(self.swarm.state[r])
        points: list[tuple[float, float]] = []
        px, py = x, y
        reads = False
        while not reads and 2 * len(points) + 4 < MAX_PLAN_ROWS:
            sx, sy = self.target_point(r, source, px, py)
            nx, ny = self.target_point(r, NEST, sx, sy)
            points += [(sx, sy), (nx, ny)]
            px, py = nx, ny
            reads = self.sim.nest.will_read(r, t)  # loops only run after warm-up
        seg = motion.go_via(t, x, y, h, points, self.v, self.omega)
        decisions = []
        if self.source_entry_hook is not None:
            cx, cy = self.centre_xy[source]
            for run in seg[1::4]:  # the outward straight run of every round
                te = motion.segment_entry(run, cx, cy, self.arena.radius)
                if te < run[T1]:
                    s = te - run[T0]
                    ex, ey = float(run[X0] + run[VX] * s), float(run[Y0] + run[VY] * s)
                    if self.game.watches_entry(r, source, ex, ey):
                        decisions.append((te, SOURCE_ENTRY, (source, ex, ey)))
        arrival = self._cap_abandonment(r, (float(seg[-1, T1]), NEST_ARRIVAL, reads))
        decisions = [d for d in decisions if d[0] < arrival[0]]
        decisions.append(arrival)
        if arrival[0] < seg[-1, T1]:
            seg = motion.cut(seg, arrival[0])
        self.activity[r] = LOOP
        self.loop_plans[r] = seg
        return Plan(seg, decisions)

    def nest_plan(self, r: int, t: float, x: float, y: float, h: float) -> Plan:
        """A committed robot's return leg alone: to a target point in the nest."""
        tx, ty = self.target_point(r, NEST, x, y)
        seg = motion.go_to(t, x, y, h, tx, ty, self.v, self.omega)
        reads = self.sim.nest.will_read(r, float(seg[-1, T1]))
        arrival = self._cap_abandonment(r, (float(seg[-1, T1]), NEST_ARRIVAL, reads))
        if arrival[0] < seg[-1, T1]:
            seg = motion.cut(seg, arrival[0])
        self.activity[r] = TO_NEST
        return Plan(seg, [arrival])

    # ------------------------------------------------------------------ avoidance
    def avoid(self, r: int, other: int) -> Plan:
        """Turn away from ``other`` (a heading at a random angle in [pi/2, pi] from the
        direction to it, on a random side), then go straight for ``avoid_straight_s``;
        a source crossed on the way counts as usual (MODEL.md 2)."""
        t = self.env.now
        x, y, h = self.swarm.pose(r, t)
        ox, oy, _ = self.swarm.pose(other, t)
        u = self.target_u[r]
        bearing = math.atan2(oy - y, ox - x)
        side = 1.0 if u.next() < 0.5 else -1.0
        heading = bearing + side * (0.5 * math.pi + 0.5 * math.pi * u.next())
        turn = float(motion.wrap_angle(heading - h))
        seg = motion.turn_run(t, x, y, h, turn, self.cfg.avoid_straight_s, self.v, self.omega)
        decision = (float(seg[-1, T1]), RESUME, None)
        run = seg[1]
        decisions = []
        state = int(self.swarm.state[r])
        if state != UNCOMMITTED and self.source_entry_hook is not None:
            cx, cy = self.centre_xy[state]
            te = motion.segment_entry(run, cx, cy, self.arena.radius)
            if te < decision[0]:
                s = te - run[T0]
                ex, ey = float(run[X0] + run[VX] * s), float(run[Y0] + run[VY] * s)
                if self.game.watches_entry(r, state, ex, ey):
                    decisions.append((te, SOURCE_ENTRY, (state, ex, ey)))
        if state == UNCOMMITTED and self.discovery_allowed:
            for source in (SOURCE_A, SOURCE_B):
                cx, cy = self.centre_xy[source]
                te = motion.segment_entry(run, cx, cy, self.arena.radius,
                                          after=self.cfg.t_warmup)
                if te < decision[0]:
                    s = te - run[T0]
                    decision = (te, DISCOVERY, (source, float(run[X0] + run[VX] * s),
                                                float(run[Y0] + run[VY] * s)))
        if decision[0] < seg[-1, T1]:
            seg = motion.cut(seg, decision[0])
        self.swarm.set_plan(r, seg, t)
        self.sim.avoidance.on_new_plan(r, t)
        return Plan(seg, [*decisions, decision])

    def resume(self, r: int, t: float, x: float, y: float, h: float) -> Plan:
        """Go on with what the robot was doing before an avoidance manoeuvre."""
        activity = self.activity[r]
        if activity == WALKING:
            return self.walk_plan(r, t, x, y, h, new_trip=False)
        if activity == HOMING_TRIP:
            return self.homing_plan(r, t, x, y, h)
        if activity == LOOP and self._outward(r, t):
            return self.loop_plan(r, t, x, y, h)
        return self.nest_plan(r, t, x, y, h)

    def _outward(self, r: int, t: float) -> bool:
        """Whether, at ``t``, robot ``r``'s loop plan had it heading for its source."""
        seg = self.loop_plans[r]
        ends = seg[1::2, T1]  # ends of the straight runs: source, nest, source, ...
        k = int(np.searchsorted(ends, t, side="right"))
        return k % 2 == 0 and k < len(ends)

    def _cap_abandonment(self, r: int, decision: tuple) -> tuple:
        if self.swarm.state[r] != UNCOMMITTED and self.t_abandon[r] < decision[0]:
            # (an abandonment time that passed during an avoidance manoeuvre acts at once)
            return (max(float(self.t_abandon[r]), self.env.now), ABANDON, None)
        return decision

    def target_point(self, r: int, area: int, x: float, y: float) -> tuple[float, float]:
        """A target point in ``area`` (MODEL.md 4, option ``visit``)."""
        cx, cy = self.centre_xy[area]
        radius = self.arena.radius
        if self.cfg.visit == "depth":
            dist = math.hypot(x - cx, y - cy)
            if dist >= radius * (1.0 - 1e-9):
                depth = radius * self.target_u[r].next()  # U[0, R] past the edge
                k = (radius - depth) / dist
                return cx + (x - cx) * k, cy + (y - cy) * k
            # already inside the area: no edge to measure a depth from, draw uniformly
        dx, dy = self.visit_point[r].next()
        return cx + radius * dx, cy + radius * dy

    # ------------------------------------------------------------------ decisions
    def decide(self, r: int, kind: int, t: float, data) -> Plan | None:
        """Handle a decision of robot ``r`` at time ``t``; returns its new plan, if any."""
        x, y, h = self.swarm.pose(r, t)
        if kind == CONTINUE:
            return self._install(r, self.walk_plan(r, t, x, y, h, new_trip=False), t)
        if kind == HOMING:
            return self._install(r, self.homing_plan(r, t, x, y, h), t)
        if kind == START_LOOP:
            return self._install(r, self.loop_plan(r, t, x, y, h), t)
        if kind == DISCOVERY:
            source, ex, ey = data
            if self.source_entry_hook is not None:
                self.source_entry_hook(r, t, source, ex, ey)  # still uncommitted here
            self.commit(r, source, t, "discovery", -1)
            return self._install(r, self.loop_plan(r, t, x, y, h), t)
        if kind == SOURCE_ENTRY:
            source, ex, ey = data
            self.source_entry_hook(r, t, source, ex, ey)
            return None
        if kind == NEST_ARRIVAL:
            self.sim.nest.visit_end(r, t, data)
            return self._install(r, self.after_nest_visit(r, t, x, y, h), t)
        if kind == ABANDON:
            self.commit(r, UNCOMMITTED, t, "abandonment", -1)
            return self._install(r, self.start_exploring(r, t, x, y, h), t)
        if kind == RESUME:
            return self._install(r, self.resume(r, t, x, y, h), t)
        raise ValueError(f"unknown decision {kind}")

    def after_nest_visit(self, r: int, t: float, x: float, y: float, h: float) -> Plan:
        state = int(self.swarm.state[r])
        if state == UNCOMMITTED:
            return self.start_exploring(r, t, x, y, h)
        return self.loop_plan(r, t, x, y, h)

    def start_exploring(self, r: int, t: float, x: float, y: float, h: float) -> Plan:
        """A new exploration trip: uniformly random heading, fresh homing clock."""
        self.t_home[r] = self._step_event_time(
            t, self.decision_u[r].steps(self.cfg.p_return)
        )
        return self.walk_plan(r, t, x, y, h, new_trip=True)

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

    # ------------------------------------------------------------------ commitment
    def commit(self, r: int, new_state: int, t: float, cause: str, partner: int) -> None:
        """Change robot ``r``'s commitment, record it, reset its per-state clocks."""
        old = int(self.swarm.state[r])
        self.swarm.state[r] = new_state
        self.sim.records.commitment(t, r, old, new_state, cause, partner)
        if new_state != UNCOMMITTED:
            self.t_abandon[r] = self._step_event_time(
                t, self.decision_u[r].steps(self.cfg.p_alpha)
            )
        else:
            self.t_abandon[r] = math.inf

