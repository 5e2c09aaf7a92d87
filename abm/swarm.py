"""The swarm's kinematic state: every robot's current plan, evaluated for all at once.

Each robot's plan (a few closed-form segments, see ``abm.motion``) is copied into one row
of a padded ``(N, K, columns)`` array, so the positions of the whole swarm at any instant
are a handful of numpy operations: find each robot's active segment, evaluate it. Past
the end of its plan a robot holds the plan's final pose, so a query at the very instant
a robot replans is exact whichever of the two happens first.
"""

from __future__ import annotations

import numpy as np

from abm.motion import H0, N_COLUMNS, T0, T1, VX, VY, X0, Y0, W, cut

UNCOMMITTED, COMMITTED_A, COMMITTED_B = 0, 1, 2
STATE_NAMES = ("U", "A", "B")
PLAN_SLOTS = 128  # K: at most K - 1 segments per plan, one slot holds the final pose


class Swarm:
    """Plans, commitment states and vectorised pose queries for ``n`` robots."""

    def __init__(self, n: int, trajectory_log: list | None = None) -> None:
        self.n = n
        self.P = np.zeros((n, PLAN_SLOTS, N_COLUMNS))
        self.T1 = np.full((n, PLAN_SLOTS), np.inf)  # segment ends, inf past a plan's end
        self.n_seg = np.zeros(n, dtype=np.int64)
        self._rows = np.arange(n)
        self.plans: list[np.ndarray | None] = [None] * n
        self.plan_state = np.zeros(n, dtype=np.int8)
        self.state = np.zeros(n, dtype=np.int8)
        self.trajectory_log = trajectory_log  # None: do not keep executed segments

    # ----------------------------------------------------------------- plans
    def set_plan(self, r: int, seg: np.ndarray, now: float) -> None:
        """Replace robot ``r``'s plan at time ``now`` (the old one is kept up to ``now``)."""
        n = len(seg)
        if n >= PLAN_SLOTS:
            raise ValueError(f"a plan holds at most {PLAN_SLOTS - 1} segments, got {n}")
        old = self.plans[r]
        if old is not None and self.trajectory_log is not None:
            done = old if now >= old[-1, T1] else cut(old, now)
            self.trajectory_log.append((r, int(self.plan_state[r]), done))
        self.plans[r] = seg
        self.plan_state[r] = self.state[r]
        self.P[r, :n] = seg
        t1 = self.T1[r]
        t1[:n] = seg[:, T1]
        t1[n:self.n_seg[r]] = np.inf
        self.n_seg[r] = n

    def flush(self, now: float) -> None:
        """Keep every robot's plan up to ``now`` in the trajectory log (end of run)."""
        if self.trajectory_log is None:
            return
        for r, seg in enumerate(self.plans):
            if seg is not None:
                self.trajectory_log.append((r, int(self.plan_state[r]), cut(seg, now)))
                self.plans[r] = None

    # ----------------------------------------------------------------- queries
    def _active(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """Each robot's segment at ``t`` and the time spent on it (past a plan's end the
        robot holds the plan's final pose)."""
        i = np.minimum(np.count_nonzero(t > self.T1, axis=1), self.n_seg - 1)
        a = self.P[self._rows, i]
        return a, np.minimum(t - a[:, T0], a[:, T1] - a[:, T0])

    def positions(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """Positions of all robots at time ``t`` (not before their plans' starts)."""
        a, dt = self._active(t)
        return a[:, X0] + a[:, VX] * dt, a[:, Y0] + a[:, VY] * dt

    def poses(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Positions and headings of all robots at time ``t``."""
        a, dt = self._active(t)
        return a[:, X0] + a[:, VX] * dt, a[:, Y0] + a[:, VY] * dt, a[:, H0] + a[:, W] * dt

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
        """(|P_U|, |P_A|, |P_B|) now."""
        c = np.bincount(self.state, minlength=3)
        return int(c[0]), int(c[1]), int(c[2])

