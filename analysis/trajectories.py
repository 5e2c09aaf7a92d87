"""Positions recomputed from the ``segments`` table (record_trajectories on).

Every recorded segment is closed-form (see sql/schema.sql), so the pose of any robot at
any instant is exact, not interpolated between samples.
"""

from __future__ import annotations

import numpy as np
import pandas as pd


def poses_at(segments: pd.DataFrame, t: float) -> pd.DataFrame:
    """Pose of every robot at time ``t``: columns robot, x, y, heading, state, area.

    ``segments`` holds one run's rows (any order). A robot whose record ends before ``t``
    keeps its last pose.
    """
    seg = segments.sort_values(["robot", "t0"])
    rows = []
    for robot, g in seg.groupby("robot", sort=True):
        t1 = g.t1.to_numpy()
        i = min(int(np.searchsorted(t1, t, side="left")), len(g) - 1)
        rows.append((robot, i, g.iloc[i]))
    out = []
    for robot, _, row in rows:
        frac = 0.0
        if row.t1 > row.t0:
            frac = float(np.clip((t - row.t0) / (row.t1 - row.t0), 0.0, 1.0))
        out.append((
            robot,
            row.x0 + (row.x1 - row.x0) * frac,
            row.y0 + (row.y1 - row.y0) * frac,
            row.heading0 + (row.heading1 - row.heading0) * frac,
            row.state,
            row.area,
        ))
    return pd.DataFrame(out, columns=["robot", "x", "y", "heading", "state", "area"])


def positions_of(segments: pd.DataFrame, robot: int, times) -> tuple[np.ndarray, np.ndarray]:
    """Positions of one robot at many times (vectorised)."""
    g = segments[segments.robot == robot].sort_values("t0")
    times = np.asarray(times, dtype=float)
    i = np.minimum(np.searchsorted(g.t1.to_numpy(), times, side="left"), len(g) - 1)
    t0, t1 = g.t0.to_numpy()[i], g.t1.to_numpy()[i]
    span = np.where(t1 > t0, t1 - t0, 1.0)
    frac = np.clip((times - t0) / span, 0.0, 1.0)
    x0, x1 = g.x0.to_numpy()[i], g.x1.to_numpy()[i]
    y0, y1 = g.y0.to_numpy()[i], g.y1.to_numpy()[i]
    return x0 + (x1 - x0) * frac, y0 + (y1 - y0) * frac


def nest_segregation(segments: pd.DataFrame, states: np.ndarray, t_from: float, t_to: float,
                     d_comm: float = 0.2, nest_radius: float = 0.3, step: float = 0.1) -> float:
    """Share of the control steps that committed robots spend in the nest with no robot of
    the other population within ``d_comm`` (MODEL.md 4, visit geometry): the paper's
    count of time steps, sampled on the control-step grid. ``states`` gives each robot's
    fixed population (1 = A, 2 = B; locked populations)."""
    times = np.arange(t_from, t_to, step)
    n = len(states)
    xy = np.array([positions_of(segments, r, times) for r in range(n)])  # (n, 2, t)
    inside = xy[:, 0] ** 2 + xy[:, 1] ** 2 < nest_radius**2  # (n, t)
    committed = states > 0
    other = (states[:, None] != states[None, :]) & committed[:, None] & committed[None, :]
    alone = inside.copy()
    for r in np.flatnonzero(committed):
        d2 = (xy[:, 0] - xy[r, 0]) ** 2 + (xy[:, 1] - xy[r, 1]) ** 2  # (n, t)
        alone[r] &= ~((d2 < d_comm**2) & other[r][:, None]).any(axis=0)
    in_nest = inside[committed].sum()
    return float(alone[committed].sum() / in_nest) if in_nest else float("nan")
