"""Contacts (proximity edges): exact intervals against brute-force distance sampling."""

from __future__ import annotations

import numpy as np
import pytest

from abm import contacts
from abm.motion import N_COLUMNS, ROTATE, STRAIGHT
from analysis.trajectories import positions_of
from tests.conftest import recorded_run

D = 0.2


def sampled_contacts(seg, n_robots: int, times: np.ndarray) -> np.ndarray:
    """(pairs, times) booleans: robots closer than D at each sampled instant."""
    xy = np.array([positions_of(seg, r, times) for r in range(n_robots)])  # (n, 2, times)
    i, j = np.triu_indices(n_robots, 1)
    dist = np.hypot(xy[i, 0] - xy[j, 0], xy[i, 1] - xy[j, 1])
    return dist < D, i, j


@pytest.mark.parametrize("seed,extra", [(0, {}), (1, {"interaction": "per_step"}),
                                        (2, {"locked": "committed", "locked_p": 20})])
def test_contact_intervals_match_dense_distance_sampling(seed, extra):
    rec = recorded_run(seed, t_max=700.0, record_contacts=True, **extra)
    seg, con = rec["segments"], rec["contacts"]
    assert len(con) > 100
    assert (con.robot_i < con.robot_j).all() and (con.t_end >= con.t_start).all()
    dt = 0.02
    times = np.arange(0.0, 700.0, dt) + dt / 3
    near, pi, pj = sampled_contacts(seg, 50, times)
    index = {(a, b): k for k, (a, b) in enumerate(zip(pi, pj, strict=True))}
    inside = np.zeros_like(near)
    boundary = np.zeros_like(near)
    for row in con.itertuples():
        k = index[(row.robot_i, row.robot_j)]
        a, b = np.searchsorted(times, [row.t_start, row.t_end])
        inside[k, a:b] = True
        # samples within one step of an end point may fall either side
        for t_edge in (row.t_start, row.t_end):
            c = np.searchsorted(times, t_edge)
            boundary[k, max(c - 1, 0):c + 1] = True
    mismatch = (near != inside) & ~boundary
    assert not mismatch.any(), f"{mismatch.sum()} sampled instants disagree"
    # total time in contact agrees with the sampled estimate
    assert (con.t_end - con.t_start).sum() == pytest.approx(near.sum() * dt, rel=0.01)


def test_contacts_of_a_pair_are_maximal_and_disjoint():
    con = recorded_run(0, t_max=700.0, record_contacts=True)["contacts"]
    for _, g in con.groupby(["robot_i", "robot_j"]):
        g = g.sort_values("t_start")
        assert (g.t_start.to_numpy()[1:] > g.t_end.to_numpy()[:-1] + 1e-9).all()


def test_contact_states_and_nest_flags_at_the_start():
    rec = recorded_run(1, t_max=700.0, record_contacts=True)
    seg, con = rec["segments"], rec["contacts"]
    sample = con.sample(200, random_state=0)
    for row in sample.itertuples():
        for robot, state, in_nest in ((row.robot_i, row.state_i, row.in_nest_i),
                                      (row.robot_j, row.state_j, row.in_nest_j)):
            mine = seg[(seg.robot == robot) & (seg.t0 <= row.t_start) & (seg.t1 >= row.t_start)]
            assert state in set(mine.state)
            x, y = positions_of(seg, robot, [row.t_start])
            assert (np.hypot(x[0], y[0]) < 0.3) == in_nest


def straight(t0, t1, x0, y0, vx, vy):
    row = np.zeros(N_COLUMNS)
    row[:] = (t0, t1, x0, y0, 0.0, vx, vy, 0.0, STRAIGHT if vx or vy else ROTATE)
    return row


def test_two_robots_crossing_head_on_touch_for_the_analytic_time():
    # robot 0 from (-1, 0) to the right, robot 1 from (1, 0.1) to the left, both at 0.1 m/s:
    # relative speed 0.2, lateral offset 0.1 -> within 0.2 for 2 sqrt(0.2^2 - 0.1^2) / 0.2 s
    a = np.array([straight(0.0, 20.0, -1.0, 0.0, 0.1, 0.0)])
    b = np.array([straight(0.0, 20.0, 1.0, 0.1, -0.1, 0.0)])
    i, j, start, end = contacts.contact_intervals([a, b], 20.0, D, 0.1)
    half = np.sqrt(D**2 - 0.1**2) / 0.2
    assert len(i) == 1
    assert start[0] == pytest.approx(10.0 - half, abs=1e-12)
    assert end[0] == pytest.approx(10.0 + half, abs=1e-12)


def test_a_contact_across_many_segments_and_windows_is_one_interval():
    # robot 0 rotates in place for ever; robot 1 circles it at 0.15 m in many short legs
    a = np.array([straight(0.0, 60.0, 0.0, 0.0, 0.0, 0.0)])
    legs = []
    angles = np.linspace(0, 6 * np.pi, 61)
    for k in range(60):
        p = 0.15 * np.array([np.cos(angles[k]), np.sin(angles[k])])
        q = 0.15 * np.array([np.cos(angles[k + 1]), np.sin(angles[k + 1])])
        legs.append(straight(k, k + 1.0, p[0], p[1], q[0] - p[0], q[1] - p[1]))
    i, j, start, end = contacts.contact_intervals([a, np.array(legs)], 60.0, D, 0.1)
    assert len(i) == 1 and start[0] == 0.0 and end[0] == pytest.approx(60.0)


def test_nest_segregation_counts_other_population_neighbours_in_the_nest():
    import pandas as pd

    from analysis.trajectories import nest_segregation

    def hold(robot, x, y):
        return {"robot": robot, "t0": 0.0, "t1": 100.0, "x0": x, "y0": y, "x1": x, "y1": y}

    # robots 0 (A) and 1 (B) together in the nest, robot 2 (A) alone in the nest, robot 3
    # (B) outside: of the three committed robots in the nest, one is never near the other
    # population
    seg = pd.DataFrame([hold(0, 0.0, 0.0), hold(1, 0.1, 0.0), hold(2, -0.25, 0.1),
                        hold(3, 1.0, 1.0)])
    share = nest_segregation(seg, np.array([1, 2, 1, 2]), 0.0, 10.0)
    assert share == pytest.approx(1 / 3)


def test_segregation_table_reads_populations_from_a_recorded_locked_run(tmp_path):
    from abm.config import build_experiment
    from abm.sweep import sweep
    from analysis.trajectories import nest_segregation, segregation_table

    db = tmp_path / "seg.duckdb"
    exp = build_experiment({"experiment": "seg", "game": "none", "locked": "committed",
                            "locked_p": 10, "t_max": 600, "record_trajectories": True,
                            "grid": {"visit": ["uniform", "depth"]}}, "seg", seeds=1)
    sweep(exp.run_specs(), db, workers=1, progress=False)
    table = segregation_table(db, t_from=300.0, t_to=600.0)
    assert sorted(table.visit) == ["depth", "uniform"] and (table.locked_p == 10).all()
    from abm.store import Store

    with Store(db, read_only=True) as store:
        run_id = table.run_id.iloc[0]
        seg = store.query("SELECT * FROM segments WHERE run_id = ?", [run_id])
    # locked_p = 10: robots 0..9 hold one population and the other 40 the other one
    per_robot = seg.groupby("robot").state.agg(lambda s: set(s))
    assert all(len(s) == 1 for s in per_robot)
    states = np.array([1 if per_robot[r] == {"A"} else 2 for r in range(50)])
    assert sorted(np.bincount(states)[1:]) == [10, 40]
    assert table.share.iloc[0] == pytest.approx(nest_segregation(seg, states, 300.0, 600.0))
    assert 0.0 < table.share.iloc[0] < 1.0


def _both_exact_solves(tracks, t_end: float, d: float = D, v: float = 0.1):
    """The spans of ``tracks`` solved by the numpy reference and by the compiled loop."""
    from abm.compiled import exact_spans

    data = tracks if isinstance(tracks, contacts._Tracks) else contacts._Tracks(tracks, t_end)
    grid = np.append(np.arange(0.0, t_end, 2.0), t_end)
    rows = data.grid_index(grid)
    pair, w0, w1 = contacts._spans(data, grid, rows, d + v * 2.0)
    pi, pj = np.divmod(pair, data.n)
    want = contacts._exact(data, grid, rows, pi, pj, w0, w1, d, block=512)
    got = exact_spans(data.segs, rows.ravel(), rows.shape[1], grid, pi, pj, w0, w1, d)
    return want, got


@pytest.mark.parametrize("n", [40, 300])
def test_the_compiled_exact_solve_is_its_numpy_reference_to_the_bit(n):
    from abm.config import default_config
    from abm.simulation import Simulation

    cfg = default_config().replace(n_robots=n, arena_scale="density", t_max=500.0,
                                   record_contacts=True)
    sim = Simulation(cfg, 5)
    sim.run()
    sim.swarm.flush(sim.env.now)
    tracks = contacts.robot_tracks(sim.records.trajectory_log, n)
    want, got = _both_exact_solves(tracks, sim.t_end)
    # spans cut into pieces and spans of one piece, over several reference blocks
    assert len(want[0]) > 1000 and len(set(want[2].tolist())) > 600
    for a, b in zip(want, got, strict=True):
        assert a.dtype == b.dtype and np.array_equal(a, b)


def test_the_compiled_exact_solve_breaks_ties_of_breakpoints_as_the_reference():
    # two robots side by side, 0.1 m apart, changing segment at the same instants (every
    # 0.5 s, and a few instants 1e-12 s apart): pieces of zero length, order keys that tie
    rng = np.random.default_rng(3)
    times = np.sort(np.concatenate((np.arange(0.0, 30.0, 0.5), [7.0 + 1e-12, 13.0 - 1e-12])))
    tracks = []
    for y in (0.0, 0.1, 0.25):
        legs, x = [], 0.0
        for t0, t1 in zip(times[:-1], times[1:], strict=True):
            vx = float(rng.uniform(-0.1, 0.1))
            legs.append(straight(t0, t1, x, y, vx, 0.0))
            x += vx * (t1 - t0)
        tracks.append(np.array(legs))
    want, got = _both_exact_solves(tracks, float(times[-1]))
    assert len(want[0]) >= 2
    for a, b in zip(want, got, strict=True):
        assert np.array_equal(a, b)


def test_the_compiled_track_lookups_are_their_numpy_references_to_the_bit():
    # the contacts table's positions and states at the contacts' starts: queries at
    # segment ends (where two rows hold the instant), with right and wrong row guesses;
    # commitment events at the query instants, robots without events
    from abm.config import default_config
    from abm.context import CommitmentEvent
    from abm.simulation import Simulation

    cfg = default_config().replace(n_robots=60, t_max=400.0, record_contacts=True)
    sim = Simulation(cfg, 2)
    sim.run()
    data = contacts._Tracks(contacts.robot_tracks(sim.records.trajectory_log, 60), sim.t_end)
    rng = np.random.default_rng(0)
    robots = rng.integers(0, 60, 20000)
    t = rng.uniform(0.0, sim.t_end, len(robots))
    right = data.index(robots, t)
    ends = rng.random(len(robots)) < 0.3  # at a segment's end: its row, or the next one's
    t[ends] = data.t1[right[ends]]
    right = data.index(robots, t)
    guess = right.copy()
    off = rng.random(len(robots)) < 0.5
    guess[off] = np.clip(right[off] + rng.integers(-2, 3, off.sum()), 0, len(data.t0) - 1)
    want = data.positions(robots, t, data.index(robots, t, guess))
    got = data.points(robots, t, guess)
    assert (guess != right).sum() > 3000 and ends.sum() > 3000
    assert all(np.array_equal(a, b) for a, b in zip(want, got, strict=True))
    events = [CommitmentEvent(float(t[k]), int(robots[k]), 0, int(rng.integers(1, 3)), "x", -1)
              for k in range(0, 4000, 7) if robots[k] % 5]  # robots 0, 5, ... never change
    events.sort(key=lambda e: e.t)
    want = contacts.states_at(events, robots, t, compiled=False)
    got = contacts.states_at(events, robots, t)
    assert got.dtype == want.dtype and np.array_equal(got, want)
    assert (want[robots % 5 == 0] == 0).all() and len(set(want[robots % 5 > 0])) == 3
