"""Collision avoidance (docs/model.md §2, option avoidance)."""

from __future__ import annotations

import numpy as np
import pytest

from abm.avoidance import _rows
from abm.config import default_config
from abm.motion import N_COLUMNS, STRAIGHT
from abm.simulation import Simulation, run
from analysis.trajectories import positions_of

D = default_config().avoid_distance


def straight(t0, t1, x0, y0, vx, vy):
    row = np.zeros((1, N_COLUMNS))
    row[0] = (t0, t1, x0, y0, 0.0, vx, vy, 0.0, STRAIGHT)
    return row


def test_head_on_approach_is_predicted_at_the_exact_instant():
    sim = Simulation(default_config().replace(avoidance=True), 0)
    av = sim.avoidance
    a = straight(0.0, 20.0, -0.5, 0.0, 0.1, 0.0)
    b = straight(0.0, 20.0, 0.5, 0.0, -0.1, 0.0)
    when = av.first_approach(_rows(a, 0.0, 10.0), _rows(b, 0.0, 10.0), 0.0, 10.0)
    assert when == pytest.approx((1.0 - D) / 0.2, abs=1e-12)
    # moving apart, or passing wide, never triggers
    c = straight(0.0, 20.0, 0.5, 0.0, 0.1, 0.0)
    assert av.first_approach(_rows(a, 0.0, 2.0), _rows(c, 0.0, 2.0), 0.0, 2.0) is None
    wide = straight(0.0, 20.0, 0.5, 0.2, -0.1, 0.0)
    assert av.first_approach(_rows(a, 0.0, 10.0), _rows(wide, 0.0, 10.0), 0.0, 10.0) is None
    # already closer than D and getting closer: now
    near = straight(0.0, 20.0, -0.45, 0.0, -0.1, 0.0)
    assert av.first_approach(_rows(a, 0.0, 1.0), _rows(near, 0.0, 1.0), 0.0, 1.0) == 0.0


def test_a_prediction_for_a_robot_that_replanned_never_acts():
    sim = Simulation(default_config().replace(avoidance=True, t_max=250.0), 0)
    sim.run()
    av = sim.avoidance
    fired = av.events
    gen = sim.swarm.generation
    av._fire(0, 1, int(gen[0]) - 1, int(gen[1]))  # robot 0 has re-planned since
    assert av.events == fired


def test_robots_never_come_closer_than_the_avoidance_distance():
    cfg = default_config().replace(avoidance=True, t_max=600.0, record_trajectories=True)
    result = run(cfg, 3)
    seg = result.tables["segments"].to_pandas()
    n = cfg.n_robots
    i, j = np.triu_indices(n, 1)
    times = np.arange(0.0, 600.0, 0.02)
    xy = np.array([positions_of(seg, r, times) for r in range(n)])  # (n, 2, t)
    dist = np.hypot(xy[i, 0] - xy[j, 0], xy[i, 1] - xy[j, 1])  # (pairs, t)
    start = dist[:, 0]
    assert start.min() >= 2 * cfg.body_radius - 1e-12  # bodies never start overlapping
    # a pair that starts closer than D never gets closer; every other pair stays >= D
    floor = np.minimum(start, D) - 1e-9
    assert (dist.min(axis=1) >= floor).all()
    # a pair that starts apart never comes within D; one that starts closer, once it has
    # separated to D, never comes closer again
    apart = start >= D
    assert apart.sum() > 1000 and (dist[apart] >= D - 1e-9).all()
    close = np.flatnonzero(~apart)
    assert len(close) > 0
    for p in close:
        out = np.flatnonzero(dist[p] >= D)
        if len(out):
            assert (dist[p, out[0]:] >= D - 1e-9).all()
    # pairs do come near: the bound is reached, not avoided by staying far apart
    assert (dist.min(axis=1) < D + 0.02).sum() > 50
    # and the swarm still forages
    assert result.summary["n_a_end"] + result.summary["n_b_end"] > 0


def test_avoidance_runs_are_deterministic():
    cfg = default_config().replace(avoidance=True, t_max=300.0)
    a, b = run(cfg, 5), run(cfg, 5)
    assert a.tables["snapshots"].equals(b.tables["snapshots"])
    assert a.tables["commitment_events"].equals(b.tables["commitment_events"])
