"""The swarm's kinematic state: every robot's current plan, evaluated for all at once.

Each robot's plan (a few closed-form segments, see ``abm.motion``) is copied into one row
of padded column arrays ``C[column, robot, slot]``, so the positions of the whole swarm
at any instant are a handful of numpy operations: find each robot's active segment,
evaluate it. One slot past the end of its plan holds the plan's final pose (a segment
that never ends and does not move), so a query at the very instant a robot replans is
exact whichever of the two happens first.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from abm.motion import H0, N_COLUMNS, ROTATE, SOURCE_NAMES, T0, T1, VX, VY, X0, Y0, W, cut

UNCOMMITTED, COMMITTED_A, COMMITTED_B = 0, 1, 2
STATE_NAMES = ("U", *SOURCE_NAMES)  # 0: uncommitted, k: committed to source k
PLAN_SLOTS = 128  # K: at most K - 1 segments per plan, one slot holds the final pose


class Swarm:
    """Plans, commitment states and vectorised pose queries for ``n`` robots."""

    def __init__(self, n: int, trajectory_log: list | None = None) -> None:
        self.n = n
        self.C = np.zeros((N_COLUMNS, n, PLAN_SLOTS))
        self.C[T1] = np.inf
        self._rows = np.arange(n)
        self._len = np.zeros(n, dtype=np.int64)  # slots in use, the final-pose slot included
        self._at = np.zeros(n, dtype=np.int64)  # active slot at the last query
        self._last_query = -np.inf
        self.plans: list[np.ndarray | None] = [None] * n
        self.plan_state = np.zeros(n, dtype=np.int8)
        self.state = np.zeros(n, dtype=np.int8)
        self.working = np.ones(n, dtype=bool)  # False: failed for good (docs/model.md §16)
        self.generation = np.zeros(n, dtype=np.int64)  # plans installed so far, per robot
        self.trajectory_log = trajectory_log  # None: do not keep executed segments
        self.plan_listeners: list[Callable[[int, float], None]] = []  # (robot, now)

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
        C = self.C
        C[:, r, :n] = seg.T
        last = seg[-1]
        dt = last[T1] - last[T0] if last[T1] < np.inf else 0.0  # (a hold plan never ends)
        C[:, r, n] = (last[T1], np.inf, last[X0] + last[VX] * dt, last[Y0] + last[VY] * dt,
                      last[H0] + last[W] * dt, 0.0, 0.0, 0.0, ROTATE)
        old_len = self._len[r]
        if old_len > n + 1:
            C[T1, r, n + 1:old_len] = np.inf
        self._len[r] = n + 1
        self._at[r] = 0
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
    def _active(self, t: float) -> np.ndarray:
        """Each robot's segment at ``t``, as columns ``(N_COLUMNS, n)``: the first slot
        ending at or after ``t`` (slots past a plan are inf-padded, so one exists).

        Queries never go back in time, so each robot's slot of the last query is kept and
        only robots whose segment has ended since are searched again."""
        at = self._at
        if t < self._last_query:  # a query back in time (analysis code): search afresh
            at[:] = 0
        self._last_query = t
        t1 = self.C[T1]
        stale = np.flatnonzero(t1[self._rows, at] < t)
        if len(stale):
            at[stale] = np.argmax(t1[stale] >= t, axis=1)
        return self.C[:, self._rows, at]

    def positions(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """Positions of all robots at time ``t`` (not before their plans' starts)."""
        a = self._active(t)
        dt = t - a[T0]
        return a[X0] + a[VX] * dt, a[Y0] + a[VY] * dt

    def poses(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Positions and headings of all robots at time ``t``."""
        a = self._active(t)
        dt = t - a[T0]
        return a[X0] + a[VX] * dt, a[Y0] + a[VY] * dt, a[H0] + a[W] * dt

    def pose(self, r: int, t: float) -> tuple[float, float, float]:
        """Position and heading of one robot at time ``t``."""
        seg = self.plans[r]
        if t >= seg[-1, T1]:
            t0, t1, x0, y0, h0, vx, vy, w, _ = seg[-1].tolist()
            dt = t1 - t0
        else:
            i = int(np.searchsorted(seg[:, T1], t, side="left"))
            t0, _, x0, y0, h0, vx, vy, w, _ = seg[i].tolist()
            dt = t - t0
        return x0 + vx * dt, y0 + vy * dt, h0 + w * dt

    def counts(self) -> tuple[int, int, int]:
        """(|P_U|, |P_A|, |P_B|) now (failed robots are in none of them)."""
        c = np.bincount(self.state, minlength=3)
        return int(c[0]) - int((~self.working).sum()), int(c[1]), int(c[2])

    def counts_by_state(self, n_sources: int) -> np.ndarray:
        """(|P_U|, |P_1|, ..., |P_K|) now."""
        return np.bincount(self.state, minlength=n_sources + 1)
