"""Recruitment and cross-inhibition through messages in the nest (docs/model.md §4.7).

Both happen only between robots that are both inside the nest and within ``d_comm``.
Scheme ``per_visit``: at the end of each nest visit the robot reads, with probability
``p_read``, one message chosen uniformly among such neighbours. Scheme ``per_step``:
at every control step each robot inside the nest reads one such message; all messages
of a step carry the senders' states at the start of the step. Every message read is
an interaction edge of the ``messages`` table, whatever its outcome.

Reads: the context, the swarm's positions and states. Emits: commitment changes (through
``Commitments``) and message reads (to the records' sink).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import simpy

from abm import compiled
from abm.commitments import Commitments
from abm.context import MessageRead, RunContext, SwarmView
from abm.swarm import BRUTE_FORCE_N, UNCOMMITTED

RECRUITED, INHIBITED, NOTHING = "recruited", "inhibited", "nothing"
_OUTCOMES = {compiled.READ_NOTHING: NOTHING, compiled.READ_RECRUITED: RECRUITED,
             compiled.READ_INHIBITED: INHIBITED}


class NestCommunication:
    """Nest messages and the commitment changes they cause."""

    COMPILED_READS = True  # False: every nest visit's read in Python (the tests' reference)

    def __init__(self, ctx: RunContext, env: simpy.Environment, swarm: SwarmView,
                 commitments: Commitments, emit: Callable[[MessageRead], None]) -> None:
        cfg = ctx.config
        self.cfg = cfg
        self.ctx = ctx
        self.env = env
        self.swarm = swarm
        self.commitments = commitments
        self.emit = emit
        self.nest_u = ctx.streams.nest
        self.active = cfg.locked == "none"
        self.nest_r = ctx.arena.radius
        self.r_nest2 = ctx.arena.radius**2
        self.nest_x, self.nest_y = ctx.arena.centres[0]
        self.d2 = cfg.d_comm**2
        self.reads = 0
        self.loss = cfg.message_loss  # docs/model.md §16.5
        self.failures = cfg.failure_fraction > 0 or cfg.failure_rate > 0

    def start(self) -> None:
        if self.active and self.cfg.interaction == "per_step":
            self.env.process(self.every_step())

    # ------------------------------------------------------------------ neighbours
    def nest_neighbours(self, r: int, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The senders robot ``r`` can read at ``t``, in robot order, with their positions:
        robots within ``d_comm`` of it, inside the nest (option ``sender_anywhere``:
        wherever they are), itself excluded. Only the reader's neighbourhood is evaluated
        (the swarm's spatial index gives the candidates; the exact tests decide)."""
        swarm = self.swarm
        if swarm.n > BRUTE_FORCE_N:  # (the reader is its own neighbour)
            return swarm.nest_senders(t, r, self.cfg.d_comm, self.d2, self.nest_x, self.nest_y,
                                      self.r_nest2, self.cfg.sender_anywhere)
        # a small swarm: every robot is a candidate
        near, x, y = swarm.senders(t, swarm.all_robots, r, self.d2, self.nest_x, self.nest_y,
                                   self.r_nest2, self.cfg.sender_anywhere)
        return near, x[near], y[near]

    def _in_nest(self, x: float, y: float) -> bool:
        return (x - self.nest_x) ** 2 + (y - self.nest_y) ** 2 < self.r_nest2

    # ------------------------------------------------------------------ per visit
    def will_read(self, r: int, t_visit: float) -> bool:
        """Whether robot ``r`` reads a message at the end of a nest visit at ``t_visit``
        (scheme per_visit, probability p_read). Drawn when the visit is planned: a visit
        without a read changes nothing, so a committed robot's loops run on without a
        decision until the next visit with a read."""
        draw = self.read_draws(r, t_visit)
        return draw is not None and draw() < self.cfg.p_read

    def read_draws(self, r: int, t_visit: float) -> Callable[[], float] | None:
        """The uniform draws that decide whether robot ``r``'s nest visits at ``t_visit``
        read (one per visit, read if below p_read), or None if such a visit cannot read:
        ``will_read`` for a run of visits at one instant of planning."""
        if not self.active or self.cfg.interaction != "per_visit" or t_visit < self.cfg.t_warmup:
            return None
        return self.nest_u[r].next

    def visit_end(self, r: int, t: float, reads: bool) -> None:
        """End of robot ``r``'s nest visit: if it reads (``will_read``), it reads one
        message of a robot inside the nest within range, chosen uniformly."""
        if not reads:
            return
        if self.COMPILED_READS:
            self._compiled_visit_end(r, t)
            return
        senders, x, y = self.nest_neighbours(r, t)
        if len(senders) == 0:
            return
        k = self.nest_u[r].index(len(senders))
        sender = int(senders[k])
        if self.loss > 0.0 and self.nest_u[r].next() < self.loss:
            return  # option message_loss: the message never arrives
        state = self.swarm.state
        self.read(r, sender, int(state[r]), int(state[sender]), t, replan=False,
                  sender_in_nest=self._in_nest(float(x[k]), float(y[k])))

    def _compiled_visit_end(self, r: int, t: float) -> None:
        """``visit_end``'s read in one compiled call (``Swarm.nest_read``): the same
        draws, response and record (the tests compare the two)."""
        cfg = self.cfg
        mine = int(self.swarm.state[r])
        code, sender, x, y = self.swarm.nest_read(
            t, r, cfg.d_comm, self.d2, self.nest_x, self.nest_y, self.r_nest2,
            cfg.sender_anywhere, self.nest_u[r], self.loss, cfg.p_rho, cfg.p_sigma)
        if code > compiled.READ_LOST:
            self.record_read(r, t, code, sender, mine, x, y)

    def record_read(self, r: int, t: float, code: int, sender: int, mine: int, x: float,
                    y: float) -> None:
        """A read found by ``compiled.nest_read`` (``code`` a response): the commitment
        change it makes, if any, then its record (``read``'s order). ``mine`` is the
        reader's state before it, ``(x, y)`` where the sender is."""
        theirs = int(self.swarm.state[sender])
        if code == compiled.READ_RECRUITED:
            self.commitments.change(r, theirs, t, "recruitment", sender, False)
        elif code == compiled.READ_INHIBITED:
            self.commitments.change(r, UNCOMMITTED, t, "cross_inhibition", sender, False)
        self.reads += 1
        self.emit(MessageRead(t, r, sender, mine, theirs, True, self._in_nest(x, y),
                              _OUTCOMES[code]))

    def read(self, reader: int, sender: int, reader_state: int, sender_state: int, t: float,
             replan: bool, sender_in_nest: bool = True) -> str:
        """The reader's response to one message (recorded); returns its outcome."""
        outcome = self._respond(reader, sender, reader_state, sender_state, t, replan)
        self.reads += 1
        self.emit(MessageRead(t, reader, sender, reader_state, sender_state, True,
                              sender_in_nest, outcome))
        return outcome

    def _respond(self, reader: int, sender: int, reader_state: int, sender_state: int,
                 t: float, replan: bool) -> str:
        if sender_state == UNCOMMITTED:
            return NOTHING
        u = self.nest_u[reader]
        if reader_state == UNCOMMITTED:
            if u.next() < self.cfg.p_rho:
                self.commitments.change(reader, sender_state, t, "recruitment", sender, replan)
                return RECRUITED
        elif reader_state != sender_state and u.next() < self.cfg.p_sigma:
            self.commitments.change(reader, UNCOMMITTED, t, "cross_inhibition", sender, replan)
            return INHIBITED
        return NOTHING

    # ------------------------------------------------------------------ per step
    def every_step(self):
        """Scheme per_step: every robot in the nest reads one message at every step."""
        env = self.env
        swarm = self.swarm
        clock = self.ctx.clock
        n = clock.steps_after(self.cfg.t_warmup) - 1
        while True:
            n += 1
            t = clock.time_of(n)
            yield env.timeout(max(0.0, t - env.now))
            # the robots that may be in the nest, or in range of one there (the index's
            # candidates, in robot order; the exact tests decide)
            reach = self.nest_r + (self.cfg.d_comm if self.cfg.sender_anywhere else 0.0)
            ids = swarm.near(t, np.array([self.nest_x]), np.array([self.nest_y]), reach)
            x, y = swarm.positions(t, ids)
            dx = x - self.nest_x
            dy = y - self.nest_y
            is_in = dx * dx + dy * dy < self.r_nest2
            if self.failures:
                is_in &= swarm.working[ids]
            local_in = np.flatnonzero(is_in)
            if len(local_in) < (1 if self.cfg.sender_anywhere else 2):
                continue
            inside = ids[local_in]
            # readers: robots inside the nest; senders: inside too, or anywhere in range
            if not self.cfg.sender_anywhere:
                local_senders = local_in
            elif self.failures:
                local_senders = np.flatnonzero(swarm.working[ids])
            else:
                local_senders = np.arange(len(ids))
            senders = ids[local_senders]
            px, py = x[local_in], y[local_in]
            sx, sy = x[local_senders], y[local_senders]
            close = (px[:, None] - sx) ** 2 + (py[:, None] - sy) ** 2 < self.d2
            close[np.arange(len(inside)), np.searchsorted(senders, inside)] = False
            reader_states = swarm.state[inside].copy()  # messages carry step-start states
            sender_states = swarm.state[senders].copy()
            for a in np.flatnonzero(close.any(axis=1)):
                reader = int(inside[a])
                choices = np.flatnonzero(close[a])
                b = int(choices[self.nest_u[reader].index(len(choices))])
                if self.loss > 0.0 and self.nest_u[reader].next() < self.loss:
                    continue
                self.read(reader, int(senders[b]), int(reader_states[a]),
                          int(sender_states[b]), t, replan=True,
                          sender_in_nest=bool(is_in[local_senders[b]]))
