"""Collision avoidance (docs/model.md §2.6, option ``avoidance``).

Two robots whose centres come within ``avoid_distance`` (``2 body_radius + avoid_gap``)
while approaching both turn away and travel straight for ``avoid_straight_s`` before
resuming their behaviour. The approach instant is predicted analytically from the two
robots' current plans: between breakpoints their relative motion is linear, so the first
instant the distance reaches the avoidance distance is a root of a quadratic.

Predictions cover a short horizon (``SCAN_S``): every ``SCAN_S`` seconds all pairs that
could meet within it are checked, and a robot that gets a new plan is checked again
against every other that could meet it. Candidate pairs come from a cell grid (the
swarm's spatial index for one robot), and their approaches are solved in compiled loops
(``compiled.first_approaches``, ``approaches_of``, ``approaches_all``); ``first_approach``,
pair by pair in Python, is their reference. Each prediction carries the plan generations
of its two robots; a prediction whose robots have re-planned since is stale and never
acts.

Reads: the swarm's plans (it listens to every new plan). Emits: ``Avoid`` re-plans.
"""

from __future__ import annotations

import math

import numpy as np
import simpy

from abm import compiled
from abm.context import Avoid, Replanner, RunContext
from abm.motion import T0, T1, VX, VY, X0, Y0
from abm.spatial import pairs_within
from abm.swarm import BRUTE_FORCE_N, Swarm

SCAN_S = 0.5  # prediction horizon (s): short, so that few pairs are candidates


class Avoidance:
    """Predicts approaches and tells the behaviour to avoid."""

    def __init__(self, ctx: RunContext, env: simpy.Environment, swarm: Swarm,
                 replanner: Replanner) -> None:
        cfg = ctx.config
        self.env = env
        self.swarm = swarm
        self.replanner = replanner
        self.active = cfg.avoidance
        if self.active:
            swarm.plan_listeners.append(self.on_new_plan)
        self.distance = cfg.avoid_distance
        self.v = cfg.world.speed
        self.horizon_end = -math.inf
        self.events = 0

    def start(self) -> None:
        if self.active:
            self.env.process(self._scan_loop())

    def _scan_loop(self):
        env = self.env
        k = 0
        while True:
            t = k * SCAN_S
            yield env.timeout(max(0.0, t - env.now))
            self.horizon_end = t + SCAN_S
            self.scan(t, None)
            k += 1

    def on_new_plan(self, robot: int, t: float) -> None:
        """Robot ``robot`` re-planned at ``t``: predict its approaches with every other."""
        if self.active and t < self.horizon_end:
            self.scan(t, robot)

    # ------------------------------------------------------------------ prediction
    def scan(self, t: float, robot: int | None) -> None:
        """Schedule the first approach, before the horizon, of every pair that could meet
        (all pairs, or those of one robot). Candidate pairs come from a cell grid (all pairs
        of a large swarm), every pair (a small one) or the swarm's spatial index (one
        robot), then the exact reach test; their approaches are solved in one compiled
        loop."""
        t_end = self.horizon_end
        swarm = self.swarm
        reach = self.distance + 2.0 * self.v * (t_end - t) + 1e-9
        d2 = self.distance * self.distance
        if robot is not None:
            if swarm.n <= BRUTE_FORCE_N:  # a small swarm: every robot is a candidate
                ids = swarm.all_robots
            else:
                rx, ry = swarm.position(robot, t)
                ids = swarm.near(t, np.array([rx]), np.array([ry]), reach)
            b, when = swarm.approaches(t, ids, robot, reach, t_end, d2)
            a = [robot] * len(b)
        elif swarm.n <= BRUTE_FORCE_N:  # a small swarm: all pairs, in one loop
            a, b, when = swarm.approaching_pairs(t, reach, t_end, d2)
            a = a.tolist()
        else:
            x, y = swarm.positions(t)
            a, b = pairs_within(x, y, reach)
            when = compiled.first_approaches(swarm.P, swarm.ends, a, b, t, t_end, d2)
            hit = np.flatnonzero(~np.isnan(when))
            a, b, when = a[hit].tolist(), b[hit], when[hit]
        if len(when) == 0:
            return
        generation = swarm.generation
        for w, ra, rb in zip(when.tolist(), a, b.tolist(), strict=True):
            self._schedule(w, ra, rb, int(generation[ra]), int(generation[rb]))

    def first_approach(self, rows_a: list, rows_b: list, t0: float, t1: float) -> float | None:
        """The reference of the compiled approaches for one pair, on plan rows as lists (see
        ``_rows``): first instant in [t0, t1] within the avoidance distance and getting
        closer (None: never)."""
        d2 = self.distance * self.distance
        ia = ib = 0
        s0 = t0
        while s0 < t1:
            ra, rb = rows_a[ia], rows_b[ib]
            s1 = min(ra[T1], rb[T1], t1)
            xa, ya, vxa, vya = _state(ra, s0)
            xb, yb, vxb, vyb = _state(rb, s0)
            px, py = xa - xb, ya - yb
            vx, vy = vxa - vxb, vya - vyb
            b_lin = px * vx + py * vy  # half the rate of change of the squared distance
            c = px * px + py * py - d2
            if c <= 0.0:
                if b_lin < 0.0:
                    return s0  # already too close and getting closer
            else:
                a_q = vx * vx + vy * vy
                disc = b_lin * b_lin - a_q * c
                if a_q > 0.0 and disc > 0.0 and b_lin < 0.0:
                    s = (-b_lin - math.sqrt(disc)) / a_q
                    if s <= s1 - s0:
                        return s0 + max(s, 0.0)
            if s1 >= t1:
                return None
            if ra[T1] <= s1 and ia + 1 < len(rows_a):
                ia += 1
            if rb[T1] <= s1 and ib + 1 < len(rows_b):
                ib += 1
            s0 = s1
        return None

    def _schedule(self, when: float, a: int, b: int, gen_a: int, gen_b: int) -> None:
        env = self.env
        event = env.timeout(max(0.0, when - env.now))
        event.callbacks.append(lambda _event: self._fire(a, b, gen_a, gen_b))

    def _fire(self, a: int, b: int, gen_a: int, gen_b: int) -> None:
        generation = self.swarm.generation
        if generation[a] != gen_a or generation[b] != gen_b:
            return  # one of them re-planned since: a stale prediction never acts
        self.events += 1
        self.replanner.replan(a, Avoid(b))
        self.replanner.replan(b, Avoid(a))


def _rows(plan: np.ndarray, t0: float, t1: float) -> list[list[float]]:
    """The rows of ``plan`` covering [t0, t1] as lists; past the plan's end the robot holds
    its final pose (a row that never ends and does not move)."""
    first = int(np.searchsorted(plan[:, T1], t0, side="left"))
    last = int(np.searchsorted(plan[:, T1], t1, side="left"))
    rows = plan[first:last + 1].tolist()
    if last >= len(plan):
        end = plan[-1]
        dt = end[T1] - end[T0]
        rows.append([end[T1], math.inf, end[X0] + end[VX] * dt, end[Y0] + end[VY] * dt,
                     0.0, 0.0, 0.0, 0.0, 0.0])
    return rows


def _state(row: list[float], t: float) -> tuple[float, float, float, float]:
    """Position at ``t`` and velocity of a segment row."""
    dt = t - row[T0]
    return row[X0] + row[VX] * dt, row[Y0] + row[VY] * dt, row[VX], row[VY]
