"""Recruitment and cross-inhibition through messages in the nest (MODEL.md 4).

Both happen only between robots that are both inside the nest and within ``d_comm``.
Scheme ``per_visit``: at the end of each nest visit the robot reads, with probability
``p_read``, one message chosen uniformly among such neighbours. Scheme ``per_step``:
at every control step each robot inside the nest reads one such message; all messages
of a step carry the senders' states at the start of the step.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from abm.swarm import UNCOMMITTED

if TYPE_CHECKING:
    from abm.simulation import Simulation


class StepClock:
    """The control-step grid ``n * tau_c``, in integer step indices (no drift)."""

    def __init__(self, tau: float) -> None:
        self.tau = tau

    def steps_after(self, t: float) -> int:
        """Index of the first step boundary strictly after ``t``."""
        return int(math.floor(t / self.tau + 1e-9)) + 1

    def time_of(self, n: int) -> float:
        return n * self.tau


class NestCommunication:
    """Nest messages and the commitment changes they cause."""

    def __init__(self, sim: Simulation) -> None:
        self.sim = sim
        cfg = sim.config
        self.cfg = cfg
        self.active = cfg.locked == "none"
        self.r_nest2 = cfg.area_radius**2
        self.nest_x, self.nest_y = sim.arena.centres[0]
        self.d2 = cfg.d_comm**2
        self.reads = 0

    def start(self) -> None:
        if self.active and self.cfg.interaction == "per_step":
            self.sim.env.process(self.every_step())

    # ------------------------------------------------------------------ neighbours
    def nest_neighbours(self, r: int, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Robots inside the nest within ``d_comm`` of robot ``r`` (itself excluded)."""
        dx = x - self.nest_x
        dy = y - self.nest_y
        near = (dx * dx + dy * dy < self.r_nest2) & ((x - x[r]) ** 2 + (y - y[r]) ** 2 < self.d2)
        near[r] = False
        return np.flatnonzero(near)

    # ------------------------------------------------------------------ per visit
    def will_read(self, r: int, t_visit: float) -> bool:
        """Whether robot ``r`` reads a message at the end of a nest visit at ``t_visit``
        (scheme per_visit, probability p_read). Drawn when the visit is planned: a visit
        without a read changes nothing, so a committed robot's loops run on without a
        decision until the next visit with a read."""
        if not self.active or self.cfg.interaction != "per_visit" or t_visit < self.cfg.t_warmup:
            return False
        return self.sim.streams.decision[r].next() < self.cfg.p_read

    def visit_end(self, r: int, t: float, reads: bool) -> None:
        """End of robot ``r``'s nest visit: if it reads (``will_read``), it reads one
        message of a robot inside the nest within range, chosen uniformly."""
        if not reads:
            return
        u = self.sim.streams.decision[r]
        x, y = self.sim.swarm.positions(t)
        senders = self.nest_neighbours(r, x, y)
        if len(senders) == 0:
            return
        sender = int(senders[u.index(len(senders))])
        self.reads += 1
        state = self.sim.swarm.state
        self.apply(r, sender, int(state[r]), int(state[sender]), t)

    def apply(self, reader: int, sender: int, reader_state: int, sender_state: int,
              t: float) -> bool:
        """The reader's response to one message; True if its commitment changed."""
        if sender_state == UNCOMMITTED:
            return False
        u = self.sim.streams.decision[reader]
        behaviour = self.sim.behaviour
        if reader_state == UNCOMMITTED:
            if u.next() < self.cfg.p_rho:
                behaviour.commit(reader, sender_state, t, "recruitment", sender)
                return True
        elif reader_state != sender_state and u.next() < self.cfg.p_sigma:
            behaviour.commit(reader, UNCOMMITTED, t, "cross_inhibition", sender)
            return True
        return False

    # ------------------------------------------------------------------ per step
    def every_step(self):
        """Scheme per_step: every robot in the nest reads one message at every step."""
        env = self.sim.env
        swarm = self.sim.swarm
        clock = self.sim.clock
        n = clock.steps_after(self.cfg.t_warmup) - 1
        while True:
            n += 1
            t = clock.time_of(n)
            yield env.timeout(max(0.0, t - env.now))
            x, y = swarm.positions(t)
            dx = x - self.nest_x
            dy = y - self.nest_y
            inside = np.flatnonzero(dx * dx + dy * dy < self.r_nest2)
            if len(inside) < 2:
                continue
            px, py = x[inside], y[inside]
            close = (px[:, None] - px) ** 2 + (py[:, None] - py) ** 2 < self.d2
            np.fill_diagonal(close, False)
            states = swarm.state[inside].copy()  # messages carry the step-start states
            for a in np.flatnonzero(close.any(axis=1)):
                reader = int(inside[a])
                choices = np.flatnonzero(close[a])
                b = int(choices[self.sim.streams.decision[reader].index(len(choices))])
                self.reads += 1
                if self.apply(reader, int(inside[b]), int(states[a]), int(states[b]), t):
                    self.sim.behaviour.interrupt(reader, "commitment")
