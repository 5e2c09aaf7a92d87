"""Positions recomputed from the ``segments`` table (record_trajectories on).

Every recorded segment is closed-form (see sql/schema.sql), so the pose of any robot at
any instant is exact, not interpolated between samples.
"""

from __future__ import annotations

from pathlib import Path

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
    the other population within ``d_comm`` (docs/model.md §4, visit geometry): the paper's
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


def segregation_table(db: str | Path, t_from: float = 1000.0, t_to: float = 4000.0) -> pd.DataFrame:
    """``nest_segregation`` of every locked-population run with recorded trajectories in
    ``db``: columns run_id, experiment, visit, locked_p, seed, share. Each robot's
    population is its (locked) commitment in its segments."""
    from abm.store import Store

    with Store(db, read_only=True) as store:
        runs = store.query(
            "SELECT run_id, experiment, visit, locked_p, seed, d_comm, area_radius "
            "FROM runs WHERE status = 'ok' AND locked = 'committed' AND record_trajectories "
            "ORDER BY experiment, visit, locked_p, seed")
        rows = []
        for run in runs.itertuples():
            seg = store.query("SELECT * FROM segments WHERE run_id = ?", [run.run_id])
            state = seg.groupby("robot").state.agg(lambda s: s.mode().iloc[0])
            states = np.array([{"A": 1, "B": 2}.get(state.get(r, ""), 0)
                               for r in range(int(seg.robot.max()) + 1)])
            share = nest_segregation(seg, states, t_from, t_to, d_comm=run.d_comm,
                                     nest_radius=run.area_radius)
            rows.append((run.run_id, run.experiment, run.visit, run.locked_p, run.seed, share))
    return pd.DataFrame(rows, columns=["run_id", "experiment", "visit", "locked_p", "seed",
                                       "share"])


def main(argv: list[str] | None = None) -> int:
    """``python -m analysis.trajectories DB``: nest segregation of every locked run."""
    import argparse

    parser = argparse.ArgumentParser(prog="python -m analysis.trajectories",
                                     description=main.__doc__)
    parser.add_argument("db")
    parser.add_argument("--t-from", type=float, default=1000.0)
    parser.add_argument("--t-to", type=float, default=4000.0)
    args = parser.parse_args(argv)
    table = segregation_table(args.db, args.t_from, args.t_to)
    if table.empty:
        print("no locked-population run with recorded trajectories in", args.db)
        return 1
    print(table.to_string(index=False))
    print()
    print(table.groupby("visit").share.agg(["count", "mean"]).to_string())
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
