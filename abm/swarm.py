"""The swarm's kinematic state: every robot's current plan, evaluated for all at once.

Each robot's plan (a few closed-form segments, see ``abm.motion``) is copied into its rows
of one padded array ``P[robot, slot, column]`` (a robot's plan contiguous, as its segment
array; the slots' end times also in ``ends[robot, slot]``), so the positions of the whole swarm,
or of the few robots an event concerns, at any instant are a handful of numpy operations:
find each robot's active segment, evaluate it. Neighbour queries go through a spatial
index (``near``) that costs what a neighbourhood holds. One slot past the end of its plan
holds the plan's final pose (a segment that never ends and does not move), so a query at
the very instant a robot replans is exact whichever of the two happens first.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np

from abm import compiled
from abm.motion import H0, N_COLUMNS, ROTATE, SOURCE_NAMES, T0, T1, VX, VY, X0, Y0, W, cut
from abm.spatial import MovingIndex

if TYPE_CHECKING:
    from abm.streams import AheadUniforms

UNCOMMITTED, COMMITTED_A, COMMITTED_B = 0, 1, 2
STATE_NAMES = ("U", *SOURCE_NAMES)  # 0: uncommitted, k: committed to source k
BRUTE_FORCE_N = 150  # neighbour queries scan every robot up to this swarm size
PLAN_SLOTS = 128  # K: at most K - 1 segments per plan, one slot holds the final pose


class Swarm:
    """Plans, commitment states and vectorised pose queries for ``n`` robots."""

    def __init__(self, n: int, trajectory_log: list | None = None, index_cell: float = 0.4,
                 index_period: float = 1.0) -> None:
        self.n = n
        self.P = np.zeros((n, PLAN_SLOTS, N_COLUMNS))
        self.P[:, :, T1] = np.inf
        self.ends = np.full((n, PLAN_SLOTS), np.inf)  # P[:, :, T1], contiguous for searches
        self._rows = np.arange(n)
        self.all_robots = self._rows  # 0 .. n - 1
        self._len = np.zeros(n, dtype=np.int64)  # slots in use, the final-pose slot included
        self._at = np.zeros(n, dtype=np.int64)  # active slot at the last query
        self._cur = np.zeros((N_COLUMNS, n))  # that slot's segment; T1 -inf: search again
        self._cur[T1] = -np.inf
        self._last_query = -np.inf
        self._xy = np.empty((4, n))  # buffers of the speaking steps (``hearers``)
        self._lone_x, self._lone_y = np.empty(n), np.empty(n)  # (``lone_receptions``)
        self._out = np.empty((3, n), dtype=np.int64)
        self._lone_ints = np.empty((2, 0), dtype=np.int64)  # (``lone_receptions``)
        self._lone_floats = np.empty((4, 0))
        self.plans: list[np.ndarray | None] = [None] * n
        self.plan_state = np.zeros(n, dtype=np.int8)
        self.state = np.zeros(n, dtype=np.int8)
        self.working = np.ones(n, dtype=bool)  # False: failed for good (docs/model.md §16)
        self.generation = np.zeros(n, dtype=np.int64)  # plans installed so far, per robot
        self.trajectory_log = trajectory_log  # None: do not keep executed segments
        self.plan_listeners: list[Callable[[int, float], None]] = []  # (robot, now)
        # neighbour queries (``near``): a cell grid rebuilt every index_period seconds; no
        # robot moves faster than the fastest segment planned so far
        self.index_cell = index_cell
        self.index_period = index_period
        self.index: MovingIndex | None = None
        self.max_speed = 0.0

    # ----------------------------------------------------------------- plans
    def set_plan(self, r: int, seg: np.ndarray, now: float) -> None:
        """Replace robot ``r``'s plan at time ``now`` (the old one is kept up to ``now``);
        the plan listeners (collision avoidance) hear of it."""
        n = len(seg)
        if n >= PLAN_SLOTS:
            raise ValueError(f"a plan holds at most {PLAN_SLOTS - 1} segments, got {n}")
        old = self.plans[r]
        if old is not None and self.trajectory_log is not None:
            done = old if now >= old[-1, T1] else cut(old, now)
            self.trajectory_log.append((r, int(self.plan_state[r]), done))
        self.plans[r] = seg
        self.plan_state[r] = self.state[r]
        self.generation[r] += 1
        # the rows, their ends and the final-pose slot, in one compiled loop
        speed2 = compiled.install(self.P, self.ends, r, seg, int(self._len[r]), float(ROTATE))
        if self.n > BRUTE_FORCE_N and speed2 > self.max_speed * self.max_speed:
            self.max_speed = math.sqrt(speed2)  # the speed bound of the spatial index
        self._len[r] = n + 1
        self._at[r] = 0
        self._cur[T1, r] = -np.inf
        for listener in self.plan_listeners:
            listener(r, now)

    def flush(self, now: float) -> None:
        """Keep every robot's plan up to ``now`` in the trajectory log (end of run)."""
        if self.trajectory_log is None:
            return
        for r, seg in enumerate(self.plans):
            if seg is not None:
                self.trajectory_log.append((r, int(self.plan_state[r]), cut(seg, now)))
                self.plans[r] = None

    # ----------------------------------------------------------------- queries
    def _refresh(self, t: float, rows: np.ndarray | None = None) -> None:
        """Make ``_cur`` hold the active segment at ``t`` of every robot of ``rows`` (all:
        None), the first slot ending at or after ``t`` (slots past a plan are inf-padded,
        so one exists).

        Queries never go back in time, so each robot's slot of its last query is kept
        (``_at``, its segment in ``_cur``) and only the queried robots whose segment has
        ended since, or whose plan changed (``_cur[T1]`` set to -inf), are searched again:
        a query touches its own robots' rows, never all N."""
        self._since(t)
        rows = self._rows if rows is None else np.asarray(rows, dtype=np.int64)
        compiled.refresh(self._cur, self._at, self.P, self.ends, t, rows)

    def _since(self, t: float) -> None:
        """Note a query at ``t``; one back in time (analysis code) searches afresh."""
        if t < self._last_query:
            self._at[:] = 0
            self._cur[T1] = -np.inf
        self._last_query = t

    def _refresh_reference(self, t: float, rows: np.ndarray | None = None) -> None:
        """``_refresh`` in numpy passes: the reference of the compiled loop."""
        self._since(t)
        ends = self._cur[T1]
        moved = np.flatnonzero(ends < t) if rows is None else rows[ends[rows] < t]
        if len(moved):
            found = np.argmax(self.ends[moved] >= t, axis=1)
            self._at[moved] = found
            self._cur[:, moved] = self.P[moved, found].T

    def _slots(self, t: float, rows: np.ndarray) -> np.ndarray:
        """The active slot at ``t`` of each robot of ``rows`` (distinct)."""
        self._refresh(t, rows)
        return self._at[rows]

    def _active(self, t: float, rows: np.ndarray | None = None) -> np.ndarray:
        """The active segment at ``t`` of every robot (or of ``rows``), as columns
        ``(N_COLUMNS, len(rows))`` (for all robots a view of the swarm's own copy: read
        it, never write)."""
        self._refresh(t, rows)
        return self._cur if rows is None else self._cur[:, rows]

    def positions(self, t: float, robots: np.ndarray | None = None
                  ) -> tuple[np.ndarray, np.ndarray]:
        """Positions at time ``t`` (not before their plans' starts) of all robots, or of
        the distinct robots ``robots`` in that order: each robot's segment refreshed and
        evaluated in one compiled loop (abm/compiled.py), the same floats as
        ``x0 + vx (t - t0)`` over the ``_active`` columns."""
        self._since(t)
        rows = self._rows if robots is None else np.asarray(robots, dtype=np.int64)
        return compiled.positions(self._cur, self._at, self.P, self.ends, t, rows)

    def census(self, t: float, centres: np.ndarray, radii: np.ndarray, present: np.ndarray,
               nest: int) -> tuple[int, int, int, int, int, int]:
        """``compiled.census`` of every robot at ``t`` (``positions``), in one call."""
        self._since(t)
        return compiled.census_at(self._cur, self._at, self.P, self.ends, t, self._rows,
                                  self.state, self.working, centres, radii, present, nest)

    def hearers(self, t: float, rows: np.ndarray, loc: np.ndarray, d2: float,
                listen: np.ndarray, speakers_hear: bool
                ) -> tuple[int, int, np.ndarray, np.ndarray]:
        """The receptions of one control step among the distinct robots ``rows``, the
        speakers at places ``loc`` of them, by ``compiled.hearers``: ``(h, o, xy, out)``,
        the number of hearers and of receptions and the swarm's buffers the loop wrote
        (the next call overwrites them): ``xy[0, :n]``, ``xy[1, :n]`` the positions of
        ``rows`` (as ``positions(t, rows)``), ``xy[2, :h]``, ``xy[3, :h]`` the hearers',
        ``out[0, :h]`` the hearers' places in ``rows``, ``out[1, :h]`` how many speakers
        each hears, ``out[2:].ravel()[:o]`` those speakers (places in ``loc``)."""
        self._since(t)
        rows = np.asarray(rows, dtype=np.int64)
        n, k = len(rows), len(loc)
        if self._xy.shape[1] < n or self._out.shape[0] < k + 2:
            self._xy = np.empty((4, max(n, self._xy.shape[1])))
            self._out = np.empty((k + 2, self._xy.shape[1]), dtype=np.int64)
        n_heard, n_opt = compiled.hearers(self._cur, self._at, self.P, self.ends, t, rows,
                                          loc, d2, listen, speakers_hear, self._xy,
                                          self._out)
        return n_heard, n_opt, self._xy, self._out

    def lone_receptions(self, times: list[float], speakers: list[int], d2: float
                        ) -> tuple[list[int], list[int], list[float], list[float], list[float],
                                   list[float]]:
        """The receptions of control steps of one speaker each, at increasing ``times``
        (every robot a candidate: a small swarm), by ``compiled.lone_receptions``, as
        lists: how many hear in each step, the hearers of every step one after the other,
        each step's speaker's x and y, the hearers' x and y (the last four may run past
        the steps and the hearers: read as far as those say). Each step's as ``hearers``."""
        h, ints, floats = self.lone_reception_arrays(np.array(times),
                                                     np.array(speakers, dtype=np.int64), d2)
        w = max(h, len(times))
        counts, heard = ints[:, :w].tolist()
        sx, sy, hx, hy = floats[:, :w].tolist()
        del counts[len(times):], heard[h:]
        return counts, heard, sx, sy, hx, hy

    def lone_reception_arrays(self, times: np.ndarray, speakers: np.ndarray, d2: float
                              ) -> tuple[int, np.ndarray, np.ndarray]:
        """``lone_receptions`` as the compiled call leaves them: the number of receptions
        ``h``, then (counts of the steps, hearers) and (speakers' x, y, hearers' x, y) in
        rows of two arrays of the swarm's, read as far as the steps and ``h`` say (until
        the next call)."""
        need = self.n * len(times)
        if self._lone_ints.shape[1] < need:
            self._lone_ints = np.empty((2, 2 * need), dtype=np.int64)
            self._lone_floats = np.empty((4, 2 * need))
        self._since(float(times[0]))
        h = compiled.lone_receptions(self._cur, self._at, self.P, self.ends, times, speakers,
                                     d2, self._lone_x, self._lone_y, self._lone_ints,
                                     self._lone_floats)
        self._last_query = float(times[-1])
        return h, self._lone_ints, self._lone_floats

    def step_hearers(self, t: float, who: np.ndarray, radius: float, d2: float,
                     listen: np.ndarray, speakers_hear: bool
                     ) -> tuple[np.ndarray, np.ndarray, int, int, np.ndarray, np.ndarray]:
        """``hearers`` over the candidates ``near`` finds within ``radius`` of the speakers
        ``who`` (distinct, sorted; a swarm with an index), from one compiled call: ``(rows,
        loc, h, o, xy, out)``, the candidates and the speakers' places among them, then
        what ``hearers`` returns."""
        self._since(t)
        grid, slack = self._index().grid_at(t, self.max_speed)
        rows, loc, n_heard, n_opt, self._xy, self._out = compiled.step_hearers(
            *grid.query(radius + slack), self._cur, self._at, self.P, self.ends, t, who, d2,
            listen, speakers_hear, self._xy, self._out)
        return rows, loc, n_heard, n_opt, self._xy, self._out

    def senders(self, t: float, rows: np.ndarray, reader: int, d2: float, nest_x: float,
                nest_y: float, r_nest2: float, anywhere: bool) -> tuple[np.ndarray, ...]:
        """The robots of ``rows`` the reader ``rows[reader]`` can read (the working ones
        in range, inside the nest unless ``anywhere``): their places in ``rows``, and the
        positions of ``rows``, as ``compiled.senders``."""
        self._since(t)
        return compiled.senders(self._cur, self._at, self.P, self.ends, t,
                                np.asarray(rows, dtype=np.int64), reader, d2, nest_x, nest_y,
                                r_nest2, anywhere, self.working)

    def approaches(self, t: float, rows: np.ndarray, robot: int, reach: float, t1: float,
                   d2: float) -> tuple[np.ndarray, np.ndarray]:
        """The robots of ``rows`` within ``reach`` of ``robot`` at ``t`` that come within
        ``sqrt(d2)`` of it while approaching before ``t1`` on their plans, and the first
        instants they do, in ``rows`` order (``compiled.approaches_of``)."""
        self._since(t)
        return compiled.approaches_of(self._cur, self._at, self.P, self.ends, t,
                                      np.asarray(rows, dtype=np.int64), robot, reach * reach,
                                      t1, d2)

    def approaching_pairs(self, t: float, reach: float, t1: float, d2: float
                          ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Every pair ``a < b`` of robots within ``reach`` of each other at ``t`` that comes
        within ``sqrt(d2)`` while approaching before ``t1`` on their plans, and the first
        instants they do, in pair order (``compiled.approaches_all``: a scan of all pairs,
        for a small swarm)."""
        self._since(t)
        return compiled.approaches_all(self._cur, self._at, self.P, self.ends, t, self._rows,
                                       reach * reach, t1, d2)

    def position(self, r: int, t: float) -> tuple[float, float]:
        """Position of one robot at ``t``: ``positions(t, [r])`` with scalar arithmetic
        (the same operations, so the same floats)."""
        self._since(t)
        ends = self.ends[r]
        at = int(self._at[r])
        if ends[at] < t:
            at = int(np.searchsorted(ends, t, side="left"))
            self._at[r] = at
            self._cur[T1, r] = -np.inf  # (the vector queries' copy: search again)
        t0, _, x0, y0, _, vx, vy, _, _ = self.P[r, at].tolist()
        dt = t - t0
        return x0 + vx * dt, y0 + vy * dt

    def poses(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Positions and headings of all robots at time ``t``."""
        a = self._active(t)
        dt = t - a[T0]
        return a[X0] + a[VX] * dt, a[Y0] + a[VY] * dt, a[H0] + a[W] * dt

    def near(self, t: float, x: np.ndarray, y: np.ndarray, radius: float) -> np.ndarray:
        """Sorted robots that may be within ``radius`` of one of the points ``(x, y)`` at
        ``t``: a superset from the spatial index (abm/spatial.py); callers apply their own
        exact test to the candidates' positions. A small swarm is its own candidate set
        (below ``BRUTE_FORCE_N`` robots a scan of all costs less than an index)."""
        if self.n <= BRUTE_FORCE_N:
            return self._rows
        return self._index().near(t, x, y, radius, self.max_speed)

    def _index(self) -> MovingIndex:
        if self.index is None:
            self.index = MovingIndex(self.positions, self.index_cell, self.index_period)
        return self.index

    def nest_senders(self, t: float, r: int, radius: float, d2: float, nest_x: float,
                     nest_y: float, r_nest2: float, anywhere: bool
                     ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """What ``senders`` gives reader ``r`` over the candidates ``near`` finds within
        ``radius`` of it (a swarm with an index): the senders in robot order and their
        positions, from one compiled call."""
        self._since(t)
        grid, slack = self._index().grid_at(t, self.max_speed)
        return compiled.nest_senders(*grid.query(radius + slack), self._cur, self._at, self.P,
                                     self.ends, t, r, d2, nest_x, nest_y, r_nest2, anywhere,
                                     self.working)

    def nest_read(self, t: float, r: int, radius: float, d2: float, nest_x: float,
                  nest_y: float, r_nest2: float, anywhere: bool, u: AheadUniforms,
                  loss: float, p_rho: float, p_sigma: float
                  ) -> tuple[int, int, float, float]:
        """Reader ``r``'s nest read at ``t`` in one compiled call (``compiled.nest_read``,
        through the index above BRUTE_FORCE_N robots): the senders within ``sqrt(d2)``
        (``radius`` for the index), the one it reads, the loss and the response drawn
        from its nest stream ``u``; ``(code, sender, x, y)``."""
        self._since(t)
        u.ahead(3)
        if self.n > BRUTE_FORCE_N:
            grid, slack = self._index().grid_at(t, self.max_speed)
            return compiled.nest_read_grid(
                *grid.query(radius + slack), self._cur, self._at, self.P, self.ends, t, r,
                d2, nest_x, nest_y, r_nest2, anywhere, self.working, u.buf, u.state,
                self.state, loss, p_rho, p_sigma, UNCOMMITTED)
        return compiled.nest_read(self._cur, self._at, self.P, self.ends, t, self._rows, r,
                                  d2, nest_x, nest_y, r_nest2, anywhere, self.working, u.buf,
                                  u.state, self.state, loss, p_rho, p_sigma, UNCOMMITTED)

    def pose(self, r: int, t: float) -> tuple[float, float, float]:
        """Position and heading of one robot at time ``t`` (on its plan; at its end past
        it), in one compiled loop over the plan's rows in ``P``."""
        return compiled.pose(self.P, self.ends, r, t, int(self._len[r]) - 1)

    def counts(self) -> tuple[int, int, int]:
        """(|P_U|, |P_A|, |P_B|) now (failed robots are in none of them)."""
        c = np.bincount(self.state, minlength=3)
        return int(c[0]) - int((~self.working).sum()), int(c[1]), int(c[2])

    def counts_by_state(self, n_sources: int) -> np.ndarray:
        """(|P_U|, |P_1|, ..., |P_K|) now."""
        return np.bincount(self.state, minlength=n_sources + 1)
