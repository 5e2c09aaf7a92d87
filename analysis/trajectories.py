"""Positions recomputed from the ``segments`` table (record_trajectories on).

Every recorded segment is closed-form (see sql/schema.sql), so the pose of any robot at
any instant is exact, not interpolated between samples.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from abm.config import World, world_geometry
from abm.motion import SOURCE_NAMES
from abm.swarm import STATE_NAMES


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


def _field(run: Any, name: str, default: Any = None) -> Any:
    """A column of a runs row (a pandas Series, a mapping or a named tuple); NULL, NaN
    and missing columns are ``default``."""
    if isinstance(run, dict | pd.Series):
        value = run.get(name, default)
    else:
        value = getattr(run, name, default)
    if value is None or value is pd.NA or (isinstance(value, float) and math.isnan(value)):
        return default
    return value


def _json_list(value: Any) -> list:
    if value is None:
        return []
    return json.loads(value) if isinstance(value, str) else list(value)


def run_world(run: Any) -> World:
    """The geometry a run used (docs/model.md §1.1), from its runs row: the nest's and the
    paper's sources' radius, the source distance and the start square after option
    ``arena_scale``; from the row's stored configuration where it has one, else from its
    columns (a row from before the option is unscaled)."""
    from types import SimpleNamespace

    from abm.config import ConfigError, make_config

    stored = _field(run, "config_json")
    if stored:
        try:
            return make_config(json.loads(stored)).world
        except (TypeError, ValueError, KeyError, ConfigError):  # an older or partial config
            pass
    keys = {"arena_scale": "none", "n_robots": 50, "area_radius": 0.0, "source_distance": 0.0,
            "start_square": 0.0, "d_comm": 0.0, "v": 0.0}
    values = {k: _field(run, k, default) for k, default in keys.items()}
    values["n_robots"] = int(values["n_robots"])
    for k in ("area_radius", "source_distance", "start_square", "d_comm", "v"):
        values[k] = float(values[k])
    return world_geometry(SimpleNamespace(**values))


def source_epochs(run: Any) -> list[dict[str, Any]]:
    """The sources of a run over time (docs/model.md §16.3), from its runs row: a list of
    epochs ``{"t": from when, "sources": [[x, y, radius, present], ...]}``, one entry per
    source slot (A, B, ... in order), the first epoch at t = 0.

    ``sources`` (JSON [[x, y, radius], ...]; NULL: the paper's two, A at (-d, 0) and B at
    (+d, 0) of radius ``area_radius``, after ``arena_scale``) are there from the start;
    ``source_events`` (JSON
    list of {t, action, ...}) change them: ``add`` places the next slot (the next
    letter), ``move`` places a source elsewhere (and there again if it was gone),
    ``remove`` takes it away. The same rules as ``abm.environment.Sources``."""
    sources = _json_list(_field(run, "sources"))
    if not sources:
        world = run_world(run)  # the paper's two, scaled with the swarm (arena_scale)
        d, r = world.source_distance, world.area_radius
        sources = [[-d, 0.0, r], [d, 0.0, r]]
    events = _json_list(_field(run, "source_events"))
    added = [e for e in events if e.get("action") == "add"]
    slots = [[float(x), float(y), float(r), True] for x, y, r in sources]
    slots += [[float(e["x"]), float(e["y"]), float(e["radius"]), False] for e in added]
    epochs = [{"t": 0.0, "sources": [list(s) for s in slots]}]
    n_added = len(sources)
    for event in events:
        if event["action"] == "add":
            k = n_added
            n_added += 1
            slots[k] = [float(event["x"]), float(event["y"]), float(event["radius"]), True]
        else:
            k = SOURCE_NAMES.index(event["source"])
            if event["action"] == "move":
                slots[k] = [float(event["x"]), float(event["y"]), float(event["radius"]), True]
            else:
                slots[k][3] = False
        epochs.append({"t": float(event["t"]), "sources": [list(s) for s in slots]})
    return epochs


def failures_configured(run: Any) -> bool:
    """Whether robots of the run may fail (failure_fraction or failure_rate above 0)."""
    return (float(_field(run, "failure_fraction", 0.0)) > 0
            or float(_field(run, "failure_rate", 0.0)) > 0)


def failed_robots(segments: pd.DataFrame) -> dict[int, float]:
    """Robots that failed (docs/model.md §16.4), with the instant they stopped, read from
    the segments of a run whose robots may fail: a failed robot is uncommitted (its
    ``failure`` commitment event, if it was committed) and stands still for the rest of
    the run, a rotation of zero angle (possibly cut into several rows at source events)
    up to the end of its record. No other robot ends so: explorers turn or move, and the
    only other pauses (nest_dwell_s) are committed robots'."""
    out: dict[int, float] = {}
    if segments.empty:
        return out
    seg = segments.sort_values(["robot", "t0"])
    robot = seg.robot.to_numpy()
    still = ((seg.kind == "rotate").to_numpy() & (seg.heading1 == seg.heading0).to_numpy()
             & (seg.state == "U").to_numpy())
    x0, y0, t0 = seg.x0.to_numpy(), seg.y0.to_numpy(), seg.t0.to_numpy()
    last = np.flatnonzero(np.r_[robot[1:] != robot[:-1], True])
    first = np.r_[0, last[:-1] + 1]
    for lo, hi in zip(first, last, strict=True):
        k = hi
        if not still[k]:
            continue
        while k > lo and still[k - 1] and x0[k - 1] == x0[hi] and y0[k - 1] == y0[hi]:
            k -= 1
        out[int(robot[hi])] = float(t0[k])
    return out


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
    fixed population (1 = A, 2 = B, k = the k-th source; 0 = none; locked populations)."""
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
            code = {name: k for k, name in enumerate(STATE_NAMES)}
            states = np.array([code.get(state.get(r, ""), 0)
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
