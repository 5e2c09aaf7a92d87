"""Environments that change and robots that fail (docs/model.md §16).

``Sources`` holds what each source offers over the run: a stock of units when sources
deplete (option ``source_capacity``, regrowing at ``source_regrowth`` units per second),
and the appearance, move or removal of sources at given times (option ``source_events``).
A committed robot's visit of its source is then a decision: it takes one unit, or finds
the source empty or gone and abandons it. ``Failures`` stops robots for good, a fraction
of them at a given time (``failure_fraction`` at ``failure_at``) and every working robot
at a rate (``failure_rate``).

Reads: the context and the arena. Emits: changes of the arena (to its listeners: the
behaviour re-plans explorers, the game recounts its sources), stock levels (snapshots),
and failures (to the listeners: the behaviour stops the robot, the game drops it).
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import simpy

from abm.context import RunContext
from abm.motion import SOURCE_NAMES, Arena


class Sources:
    """The sources' stocks and the events that change the arena."""

    def __init__(self, ctx: RunContext, env: simpy.Environment) -> None:
        cfg = ctx.config
        self.env = env
        self.arena: Arena = ctx.arena
        slots = self.arena.n_sources + 1
        self.capacity = math.inf if cfg.source_capacity is None else cfg.source_capacity
        self.regrowth = cfg.source_regrowth
        self.stock = np.full(slots, self.capacity)
        self.t_stock = np.zeros(slots)
        self.events = list(cfg.source_events or ())
        # source visits are decisions only when a source can be empty or gone
        self.checked = cfg.source_capacity is not None or bool(self.events)
        self.listeners: list[Callable[[float], None]] = []
        self.history: list[tuple[float, Arena]] = [(0.0, self.arena.copy())]
        self.taken = 0

    @property
    def changes(self) -> bool:
        """Whether the arena or the stocks change during the run."""
        return self.checked

    def start(self) -> None:
        if self.events:
            self.env.process(self._events())

    # ------------------------------------------------------------------ stocks
    def level(self, source: int, t: float) -> float:
        """Units source ``source`` holds at ``t`` (regrowth counted up to ``t``)."""
        if math.isinf(self.capacity):
            return math.inf
        grown = self.stock[source] + self.regrowth * (t - self.t_stock[source])
        return min(self.capacity, grown)

    def levels(self, t: float) -> list[float]:
        return [self.level(s, t) for s in range(1, self.arena.n_sources + 1)]

    def take(self, source: int, t: float, x: float, y: float) -> bool:
        """A visit at (x, y) of source ``source`` at ``t``: True if the source is there
        and had a unit, which the visit takes; False if it is gone, elsewhere or empty."""
        arena = self.arena
        if not arena.present[source]:
            return False
        cx, cy = arena.centres[source]
        if (x - cx) ** 2 + (y - cy) ** 2 > arena.radii[source] ** 2 * (1 + 1e-9):
            return False  # the source moved away from the point the robot remembers
        if math.isinf(self.capacity):
            return True
        level = self.level(source, t)
        self.t_stock[source] = t
        if level < 1.0:
            self.stock[source] = level
            return False
        self.stock[source] = level - 1.0
        self.taken += 1
        return True

    # ------------------------------------------------------------------ events
    def _events(self):
        env = self.env
        added = len(self.history[0][1].sources())
        for event in self.events:
            yield env.timeout(max(0.0, event["t"] - env.now))
            t = env.now
            if event["action"] == "add":
                added += 1
                self.arena.place(added, event["x"], event["y"], event["radius"])
                self.stock[added], self.t_stock[added] = self.capacity, t
            else:
                source = SOURCE_NAMES.index(event["source"]) + 1
                if event["action"] == "move":
                    self.arena.place(source, event["x"], event["y"], event["radius"])
                else:
                    self.arena.remove(source)
            self.history.append((t, self.arena.copy()))
            for listener in self.listeners:
                listener(t)


class Failures:
    """Robots that stop for good: a fraction at one instant, and all at a rate."""

    def __init__(self, ctx: RunContext, env: simpy.Environment, n: int) -> None:
        cfg = ctx.config
        self.env = env
        self.listeners: list[Callable[[int, float], None]] = []
        self.times = np.full(n, math.inf)
        self.active = cfg.failure_fraction > 0 or cfg.failure_rate > 0
        if not self.active:
            return
        rng = ctx.streams.failures
        if cfg.failure_rate > 0:
            self.times = rng.exponential(1.0 / cfg.failure_rate, n)
        k = int(round(cfg.failure_fraction * n))
        if k:
            chosen = rng.choice(n, k, replace=False)
            self.times[chosen] = np.minimum(self.times[chosen], cfg.failure_at)
        self.failed = np.zeros(n, bool)

    def start(self) -> None:
        if self.active:
            self.env.process(self._run())

    def _run(self):
        """Robots failing at the same instant fail together (nothing happens between)."""
        env = self.env
        order = np.argsort(self.times, kind="stable")
        k = 0
        while k < len(order) and math.isfinite(self.times[order[k]]):
            t = float(self.times[order[k]])
            yield env.timeout(max(0.0, t - env.now))
            while k < len(order) and self.times[order[k]] == t:
                r = int(order[k])
                self.failed[r] = True
                for listener in self.listeners:
                    listener(r, env.now)
                k += 1
