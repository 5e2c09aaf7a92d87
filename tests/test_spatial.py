"""The spatial index (abm/spatial.py) and the queries built on it equal brute force."""

from __future__ import annotations

import numpy as np
import pytest
import simpy
from hypothesis import given, settings
from hypothesis import strategies as st

from abm import spatial
from abm.config import default_config
from abm.simulation import Simulation

scenes = st.tuples(
    st.integers(0, 2**31 - 1),             # seed
    st.integers(0, 120),                   # points
    st.floats(0.05, 3.0),                  # spread of the scene (m)
    st.floats(0.01, 1.0),                  # query radius (m)
    st.floats(0.01, 1.5),                  # cell side (m)
)


def _points(seed: int, n: int, spread: float):
    rng = np.random.default_rng(seed)
    # clustered and far-off points, negative coordinates, exact cell edges
    x = rng.normal(0.0, spread, n)
    y = rng.normal(0.0, spread, n)
    if n > 3:
        x[0], y[0] = 0.0, 0.0
        x[1], y[1] = x[0] + spread, y[0]  # on a cell edge for some cells
        x[2], y[2] = 1e4, -1e4            # far away
    return x, y


@settings(max_examples=200, deadline=None)
@given(scenes)
def test_near_holds_every_point_within_the_radius(scene):
    seed, n, spread, radius, cell = scene
    x, y = _points(seed, n, spread)
    grid = spatial.CellGrid(x, y, cell)
    rng = np.random.default_rng(seed + 1)
    m = int(rng.integers(0, 30))  # the speakers of a step: none, one or many
    qx, qy = rng.normal(0.0, spread, m), rng.normal(0.0, spread, m)
    found = grid.near(qx, qy, radius)
    assert np.all(np.diff(found) > 0)  # sorted, distinct
    d2 = (x[:, None] - qx) ** 2 + (y[:, None] - qy) ** 2
    brute = np.flatnonzero((d2 <= radius * radius).any(axis=1))
    assert set(brute) <= set(found)
    # with the exact test applied to the candidates: exactly brute force
    exact = found[((x[found, None] - qx) ** 2 + (y[found, None] - qy) ** 2
                   <= radius * radius).any(axis=1)]
    assert exact.tolist() == brute.tolist()
    for k in range(min(m, 3)):  # the one-point query is the same query
        one = grid.near_point(float(qx[k]), float(qy[k]), radius)
        assert one.tolist() == grid.near(qx[k:k + 1], qy[k:k + 1], radius).tolist()
        assert set(np.flatnonzero(d2[:, k] <= radius * radius)) <= set(one)
    # the compiled query (the swarm's, whatever the number of points) is the numpy query
    assert grid.near_points(qx, qy, radius).tolist() == found.tolist()


@settings(max_examples=200, deadline=None)
@given(scenes)
def test_pairs_within_equals_all_pairs_in_triu_order(scene):
    seed, n, spread, radius, _ = scene
    x, y = _points(seed, n, spread)
    i, j = spatial.pairs_within(x, y, radius)
    close = (x[:, None] - x) ** 2 + (y[:, None] - y) ** 2 <= radius * radius
    brute = np.argwhere(np.triu(close, k=1))
    assert np.array_equal(np.column_stack((i, j)).reshape(-1, 2), brute.reshape(-1, 2))


@settings(max_examples=100, deadline=None)
@given(scenes, st.integers(1, 5))
def test_pairs_in_frames_holds_every_close_pair_of_each_frame(scene, frames):
    seed, n, spread, _, cell = scene
    rng = np.random.default_rng(seed)
    x = rng.normal(0.0, spread, (n, frames))
    y = rng.normal(0.0, spread, (n, frames))
    label = np.repeat(np.arange(n), frames)
    frame = np.tile(np.arange(frames), n)
    i, j, f = spatial.pairs_in_frames(x.ravel(), y.ravel(), frame, label, cell)
    assert np.all(i < j)
    got = set(zip(i.tolist(), j.tolist(), f.tolist(), strict=True))
    assert len(got) == len(i)  # no pair twice
    for k in range(frames):
        d2 = (x[:, None, k] - x[:, k]) ** 2 + (y[:, None, k] - y[:, k]) ** 2
        for a, b in np.argwhere(np.triu(d2 <= cell * cell, k=1)):
            assert (a, b, k) in got


@pytest.fixture(scope="module")
def running():
    """A crowded run stopped midway (avoidance on: plans change often)."""
    cfg = default_config().replace(avoidance=True, t_max=300.0, game="spatial", p_s=0.01)
    sim = Simulation(cfg, 3)
    sim.run(until=230.0)
    return sim


def test_positions_of_some_robots_equal_those_of_all(running):
    swarm = running.swarm
    rng = np.random.default_rng(0)
    t = running.env.now
    for dt in np.sort(rng.uniform(0.0, 5.0, 20)):
        robots = np.sort(rng.choice(swarm.n, rng.integers(1, 10), replace=False))
        x, y = swarm.positions(t + dt, robots)
        ax, ay = swarm.positions(t + dt)
        assert np.array_equal(x, ax[robots]) and np.array_equal(y, ay[robots])


def test_compiled_pose_queries_equal_their_numpy_reference(running):
    # the same swarm queried twice at the same instants, once by the compiled loops, once
    # by the numpy reference: slots, segments and positions to the bit
    import copy

    from abm.motion import T0, VX, VY, X0, Y0

    swarm = running.swarm
    ref = copy.copy(swarm)  # its own query state, the same plans
    ref._cur, ref._at = swarm._cur.copy(), swarm._at.copy()
    rng = np.random.default_rng(2)
    t0 = running.env.now
    for t in np.sort(t0 + rng.uniform(0.0, 60.0, 40)).tolist():  # segments end meanwhile
        robots = np.sort(rng.choice(swarm.n, int(rng.integers(1, 12)), replace=False))
        x, y = swarm.positions(t, robots)
        ref._refresh_reference(t, robots)
        a = ref._cur[:, robots]
        dt = t - a[T0]
        assert np.array_equal(x, a[X0] + a[VX] * dt) and np.array_equal(y, a[Y0] + a[VY] * dt)
        x, y = swarm.positions(t)
        ref._refresh_reference(t)
        a = ref._cur
        dt = t - a[T0]
        assert np.array_equal(x, a[X0] + a[VX] * dt) and np.array_equal(y, a[Y0] + a[VY] * dt)
        assert np.array_equal(swarm._at, ref._at) and np.array_equal(swarm._cur, ref._cur)
    # a query back in time searches afresh, in both
    x, y = swarm.positions(t0)
    ref._refresh_reference(t0)
    assert np.array_equal(swarm._cur, ref._cur) and np.array_equal(swarm._at, ref._at)


def test_the_receptions_of_a_step_equal_the_all_pairs_matrix(running):
    # compiled.hearers against the numpy matrix of (speaker, robot) distances, with the
    # listening mask and both values of hear_while_speaking, on crowded steps of 1 to 6
    # speakers among some robots or all of them
    swarm = running.swarm
    rng = np.random.default_rng(4)
    t0 = running.env.now
    d2 = 0.2**2
    seen_multi = 0
    for t in np.sort(t0 + rng.uniform(0.0, 20.0, 60)).tolist():
        rows = (swarm.all_robots if rng.random() < 0.5 else
                np.sort(rng.choice(swarm.n, int(rng.integers(8, swarm.n)), replace=False)))
        loc = np.sort(rng.choice(len(rows), int(rng.integers(1, 7)), replace=False))
        listen = rng.random(swarm.n) < 0.8
        speakers_hear = bool(rng.random() < 0.5)
        n_heard, n_opt, xy, out = swarm.hearers(t, rows, loc, d2, listen, speakers_hear)
        x, y = xy[0, :len(rows)].copy(), xy[1, :len(rows)].copy()
        heard, n_options = out[0, :n_heard].copy(), out[1, :n_heard].copy()
        options = out[2:].ravel()[:n_opt].copy()
        assert np.array_equal(xy[2, :n_heard], x[heard])  # the hearers' positions
        assert np.array_equal(xy[3, :n_heard], y[heard])
        ax, ay = swarm.positions(t, rows)
        assert np.array_equal(x, ax) and np.array_equal(y, ay)
        reach = (x[loc, None] - x) ** 2 + (y[loc, None] - y) ** 2 < d2
        reach[np.arange(len(loc)), loc] = False
        if not speakers_hear:
            reach[:, loc] = False
        reach[:, ~listen[rows]] = False
        expected = np.flatnonzero(reach.any(axis=0))
        assert heard.tolist() == expected.tolist()
        assert n_options.tolist() == reach[:, expected].sum(axis=0).tolist()
        assert options.tolist() == [j for m in expected for j in np.flatnonzero(reach[:, m])]
        seen_multi += int((n_options > 1).sum())
    assert seen_multi > 0  # some robots hear two speakers at once


def test_a_readers_senders_equal_the_numpy_tests(running):
    # compiled.senders against the numpy form: in range, inside the nest (or anywhere),
    # working, the reader excluded
    swarm = running.swarm
    nest_x, nest_y, nest_r = running.arena.discs()[0]
    rng = np.random.default_rng(5)
    t0 = running.env.now
    found_some = 0
    for t in np.sort(t0 + rng.uniform(0.0, 20.0, 40)).tolist():
        rows = np.sort(rng.choice(swarm.n, int(rng.integers(5, swarm.n + 1)), replace=False))
        reader = int(rng.integers(len(rows)))
        anywhere = bool(rng.random() < 0.5)
        d2 = float(rng.uniform(0.05, 0.6)) ** 2
        with pytest.MonkeyPatch.context() as patch:
            patch.setattr(swarm, "working", rng.random(swarm.n) < 0.8)
            near, x, y = swarm.senders(t, rows, reader, d2, nest_x, nest_y, nest_r**2,
                                       anywhere)
            ax, ay = swarm.positions(t, rows)
            want = (ax - ax[reader]) ** 2 + (ay - ay[reader]) ** 2 < d2
            if not anywhere:
                want &= (ax - nest_x) ** 2 + (ay - nest_y) ** 2 < nest_r**2
            want &= swarm.working[rows] & (rows != rows[reader])
        assert np.array_equal(x, ax) and np.array_equal(y, ay)
        assert near.tolist() == np.flatnonzero(want).tolist()
        found_some += len(near)
    assert found_some > 0


def test_the_compiled_areas_equal_the_numpy_areas(running):
    # Arena.area_of of 1-D points (one compiled loop) and of the same points in 2-D (numpy)
    arena = running.arena
    rng = np.random.default_rng(6)
    x, y = rng.uniform(-4.0, 4.0, 2000), rng.uniform(-2.0, 2.0, 2000)
    cx, cy, _ = zip(*arena.discs(), strict=True)
    x[:3], y[:3] = cx, cy  # the centres themselves
    one = arena.area_of(x, y)
    assert one.tolist() == arena.area_of(x[None, :], y[None, :])[0].tolist()
    assert set(one.tolist()) == {-1, 0, 1, 2}


@pytest.mark.parametrize("absent", [(), (2,), (1, 3)])
def test_a_snapshots_census_is_the_numpy_count(absent):
    # compiled.census against Swarm.counts' bincount and Arena.area_of's areas: states,
    # failed robots, absent sources, points on the rims and outside every area
    from abm import compiled
    from abm.motion import NEST, Arena

    centres = [(0.0, 0.0), (-2.5, 0.0), (2.5, 0.0), (0.0, 2.5)]
    radii = [1.0, 0.3, 0.3, 0.4]
    present = np.ones(4, bool)
    present[list(absent)] = False
    arena = Arena(centres, radii, present)
    rng = np.random.default_rng(7)
    x, y = rng.uniform(-3.5, 3.5, 3000), rng.uniform(-1.5, 3.5, 3000)
    x[:4], y[:4] = (1.0, -2.2, 2.5, 0.0), (0.0, 0.0, 0.3, 2.9)  # on a rim: outside
    state = rng.integers(0, 4, 3000).astype(np.int8)
    working = rng.random(3000) > 0.2
    state[~working] = 0  # a failed robot is uncommitted
    area = arena.area_of(x, y)
    counts = np.bincount(state, minlength=3)
    got = compiled.census(x, y, state, working, arena.centres, arena.radii, arena.present,
                          NEST)
    assert got == (counts[0], counts[1], counts[2], int((~working).sum()),
                   int(np.count_nonzero(area == NEST)), int(np.count_nonzero(area > NEST)))
    assert 0 < got[4] < 3000 and 0 < got[5] < 3000


def test_an_installed_plan_and_its_poses_follow_the_plan(running):
    # compiled.install and compiled.pose against the plan itself: its rows and ends, the
    # final pose after them, inf past it, and the pose of the numpy search at any instant
    from abm import motion
    from abm.motion import H0, T0, T1, VX, VY, X0, Y0, W
    from abm.swarm import Swarm

    swarm = Swarm(3)
    rng = np.random.default_rng(7)
    for size in (40, 3, 17):  # a shorter plan after a longer one: the old ends are cleared
        seg = motion.walk(1.0, 0.2, -0.3, 0.5, rng.uniform(-3, 3, size), rng.uniform(
            0.5, 4.0, size), 0.1, 2.0)
        swarm.set_plan(1, seg, 1.0)
        n = len(seg)
        assert np.array_equal(swarm.P[1, :n], seg) and np.array_equal(swarm.ends[1, :n],
                                                                      seg[:, T1])
        t0, t1, x0, y0, h0, vx, vy, w, _ = seg[-1].tolist()
        dt = t1 - t0
        assert swarm.P[1, n].tolist() == [t1, np.inf, x0 + vx * dt, y0 + vy * dt,
                                          h0 + w * dt, 0.0, 0.0, 0.0, motion.ROTATE]
        assert np.all(swarm.ends[1, n:] == np.inf)
        for t in [*rng.uniform(0.5, t1 + 5.0, 50).tolist(), *seg[:, T1].tolist()]:
            i = min(int(np.searchsorted(seg[:, T1], t, side="left")), n - 1)
            dt = (t if t < seg[-1, T1] else seg[i, T1]) - seg[i, T0]
            assert swarm.pose(1, t) == (seg[i, X0] + seg[i, VX] * dt,
                                        seg[i, Y0] + seg[i, VY] * dt,
                                        seg[i, H0] + seg[i, W] * dt)


def test_speaking_steps_without_events_change_nothing():
    # the speaking steps taken at once (no SimPy timeout) against the same run made with
    # a timeout for every step: the same tables, the same event count
    from abm.simulation import result_of, run

    cfg = default_config().replace(game="spatial", p_s=0.01, t_max=1500.0)
    sim = Simulation(cfg, 4)
    sim.run()
    fast = result_of(sim)
    assert sim.speaking.inline_steps > 100  # most steps
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(simpy.Environment, "peek", lambda self: -np.inf)  # never before
        slow = run(cfg, 4)
    assert fast.summary["n_events"] == slow.summary["n_events"]
    for name, table in fast.tables.items():
        if name != "runs":
            assert table.equals(slow.tables[name]), name
    assert len(fast.tables["games"]) > 100


@pytest.mark.parametrize("game, p_s, seed, cut", [
    ("classic", 0.01, 1, True),     # converges inside a batch: its last 4 steps left
    ("spatial", 0.01, 2, True),     # the same, 5 steps left
    ("spatial", 0.01, 3, False),
])  # (the category game plays its steps at once: tests/test_category.py)
def test_one_speaker_steps_taken_together_equal_the_steps_one_by_one(game, p_s, seed, cut):
    # abm.speaking's _batch (the one-speaker steps before the next event, their
    # receptions in one compiled call) against every step by Speaking.step: the same
    # tables, event count and steps, whether or not convergence stops the run in a batch
    from abm.simulation import result_of
    from abm.speaking import Speaking

    cfg = default_config().replace(game=game, p_s=p_s, t_max=3000.0)
    runs, left = [], []
    for batch in (True, False):
        with pytest.MonkeyPatch.context() as patch:
            patch.setattr(Speaking, "BATCH", batch)
            if batch:  # the steps a batch leaves to the loop (stopped in it), recorded
                take = Speaking._batch

                def recorded(self, times, who, take=take):
                    rest = take(self, times, who)
                    left.append((len(times), len(rest)))
                    return rest

                patch.setattr(Speaking, "_batch", recorded)
            sim = Simulation(cfg, seed)
            sim.run()
        runs.append((result_of(sim), sim.speaking))
    (fast, together), (slow, alone) = runs
    assert together.batched and not alone.batched
    assert sum(n for n, _ in left) > 0.6 * together.n_steps  # most steps in a batch
    assert sum(n for n, _ in left) > 1.5 * len(left)  # several steps a batch on average
    assert any(rest for _, rest in left) == cut
    assert (together.n_steps, together.inline_steps) == (alone.n_steps, alone.inline_steps)
    assert fast.summary["n_events"] == slow.summary["n_events"]
    assert fast.summary["t_end"] < 3000.0
    for name, table in fast.tables.items():
        if name != "runs":
            assert table.equals(slow.tables[name]), name
    assert len(fast.tables["games"]) > 1000


def test_the_receptions_of_lone_speakers_equal_each_steps_receptions(running):
    # compiled.lone_receptions, steps at increasing times, against compiled.hearers for
    # each step alone: the same hearers in robot order, the same floats
    swarm = running.swarm
    rng = np.random.default_rng(5)
    t = running.env.now
    times = sorted((t + rng.uniform(0.0, 1.0, 12)).tolist())
    who = rng.integers(0, swarm.n, 12).tolist()
    d2 = 1.5**2  # (wider than d_comm: many hearers)
    counts, heard, sx, sy, hx, hy = swarm.lone_receptions(times, who, d2)
    first = 0
    for k, (tk, s) in enumerate(zip(times, who, strict=True)):
        n_heard, _, xy, out = swarm.hearers(tk, swarm.all_robots, np.array([s]), d2,
                                            np.ones(swarm.n, dtype=bool), True)
        end = first + counts[k]
        assert heard[first:end] == out[0, :n_heard].tolist()
        assert hx[first:end] == xy[2, :n_heard].tolist()
        assert hy[first:end] == xy[3, :n_heard].tolist()
        assert (sx[k], sy[k]) == (xy[0, s], xy[1, s])
        first = end
    assert first > 50  # robots heard


def test_a_run_through_the_index_equals_a_run_scanning_every_robot():
    # 300 robots query the moving cell grid (speakers' hearers, readers' senders, in the
    # compiled kernels); with BRUTE_FORCE_N above N every query scans the whole swarm
    import abm.interactions
    import abm.speaking
    import abm.swarm
    from abm.simulation import result_of

    cfg = default_config().replace(n_robots=300, arena_scale="density", game="spatial",
                                   p_s=0.004, t_max=700.0)
    results = []
    for brute_force_n in (abm.swarm.BRUTE_FORCE_N, 10**9):
        with pytest.MonkeyPatch.context() as patch:
            for module in (abm.swarm, abm.speaking, abm.interactions):
                patch.setattr(module, "BRUTE_FORCE_N", brute_force_n)
            sim = Simulation(cfg, 6)
            sim.run()
        results.append(result_of(sim))
        index = sim.swarm.index
        assert (index.rebuilds > 100) if brute_force_n < 300 else index is None
    fast, slow = results
    assert fast.summary["n_events"] == slow.summary["n_events"]
    for name, table in fast.tables.items():
        if name != "runs":
            assert table.equals(slow.tables[name]), name
    assert len(fast.tables["games"]) > 10000 and len(fast.tables["messages"]) > 500


def test_the_swarm_index_finds_every_robot_in_range(running):
    swarm = running.swarm
    rng = np.random.default_rng(1)
    t0 = running.env.now
    for t in np.sort(t0 + rng.uniform(0.0, 3.0, 30)):  # across rebuilds of the index
        x, y = swarm.positions(float(t))
        r = int(rng.integers(swarm.n))
        radius = float(rng.uniform(0.05, 0.5))
        found = swarm.near(float(t), x[r:r + 1], y[r:r + 1], radius)
        brute = np.flatnonzero((x - x[r]) ** 2 + (y - y[r]) ** 2 <= radius * radius)
        assert set(brute) <= set(found.tolist())


def test_compiled_approaches_equal_the_pairwise_loop(running):
    from abm import compiled
    from abm.avoidance import _rows

    av = running.avoidance
    swarm = running.swarm
    t0 = running.env.now
    a, b = np.triu_indices(swarm.n, 1)
    d2 = av.distance * av.distance
    found = 0
    for t1 in (t0 + 0.5, t0 + 5.0):  # the scans' horizon, and one that finds approaches
        ref = [av.first_approach(_rows(swarm.plans[i], t0, t1), _rows(swarm.plans[j], t0, t1),
                                 t0, t1) for i, j in zip(a.tolist(), b.tolist(), strict=True)]
        ref = np.array([np.nan if w is None else w for w in ref])
        for when in (compiled.first_approaches(swarm.P, swarm.ends, a, b, t0, t1, d2),
                     compiled.first_approaches(swarm.P, swarm.ends, b, a, t0, t1, d2)):
            assert np.array_equal(np.isnan(when), np.isnan(ref))
            assert np.array_equal(when[~np.isnan(ref)], ref[~np.isnan(ref)])  # to the bit
        found += int((~np.isnan(ref)).sum())
    assert found > 5  # the crowded scene has approaches to find


@settings(max_examples=30, deadline=None)
@given(dt=st.floats(0.0, 20.0), horizon=st.floats(0.0, 6.0))
def test_all_pairs_approaches_equal_the_grid_scan(running, dt, horizon):
    # Swarm.approaching_pairs (a small swarm's scan: all pairs in one compiled loop)
    # against the grid's pairs (abm.spatial.pairs_within) and the compiled pair solve, in
    # the same order, to the bit
    from abm import compiled
    from abm.spatial import pairs_within

    av, swarm = running.avoidance, running.swarm
    t = running.env.now + dt
    reach = av.distance + 2.0 * av.v * horizon + 1e-9
    d2 = av.distance**2
    a, b, when = swarm.approaching_pairs(t, reach, t + horizon, d2)
    x, y = swarm.positions(t)
    ga, gb = pairs_within(x, y, reach)
    gw = compiled.first_approaches(swarm.P, swarm.ends, ga, gb, t, t + horizon, d2)
    hit = ~np.isnan(gw)
    assert a.tolist() == ga[hit].tolist() and b.tolist() == gb[hit].tolist()
    assert when.tolist() == gw[hit].tolist()


@settings(max_examples=40, deadline=None)
@given(robot=st.integers(0, 49), dt=st.floats(0.0, 20.0), horizon=st.floats(0.0, 6.0),
       some=st.integers(0, 2**50))
def test_one_robots_approaches_equal_the_reach_test_and_the_pairwise_loop(running, robot, dt,
                                                                          horizon, some):
    # Swarm.approaches (one compiled loop) against the numpy reach test and the pairwise
    # reference, over all robots or a subset (the spatial index's candidates), at instants
    # past the scene's (plans' ends included), to the bit
    from abm.avoidance import _rows

    av, swarm = running.avoidance, running.swarm
    t = running.env.now + dt
    t1 = t + horizon
    reach = av.distance + 2.0 * av.v * horizon + 1e-9
    mask = np.array([(some >> k) & 1 for k in range(swarm.n)], dtype=bool) | (some % 3 == 0)
    rows = np.flatnonzero(mask)
    who, when = swarm.approaches(t, rows, robot, reach, t1, av.distance**2)
    x, y = swarm.positions(t)
    close = (x[rows] - x[robot]) ** 2 + (y[rows] - y[robot]) ** 2 <= reach * reach
    expected = []
    for rb in rows[close & (rows != robot)].tolist():
        w = av.first_approach(_rows(swarm.plans[robot], t, t1), _rows(swarm.plans[rb], t, t1),
                              t, t1)
        if w is not None:
            expected.append((rb, w))
    assert list(zip(who.tolist(), when.tolist(), strict=True)) == expected


def _all_pairs_candidates(data, grid, rows, reach):
    """The coarse pass before the grid: every pair at every window (the reference)."""
    n = data.n
    n_windows = len(grid) - 1
    times = np.broadcast_to(grid, (n, len(grid)))
    robots = np.broadcast_to(np.arange(n)[:, None], times.shape)
    x, y = data.positions(robots.ravel(), times.ravel(), rows.ravel())
    x = x.reshape(n, len(grid)).astype(np.float32)
    y = y.reshape(n, len(grid)).astype(np.float32)
    limit = np.float32((2.0 * reach + 1e-6) ** 2)
    codes = []
    for i in range(n - 1):
        sq = (x[i + 1:] - x[i]) ** 2 + (y[i + 1:] - y[i]) ** 2
        near = sq <= limit
        p, w = np.nonzero(near[:, :-1] & near[:, 1:])
        ok = np.sqrt(sq[p, w]) + np.sqrt(sq[p, w + 1]) <= 2.0 * reach + 1e-6
        codes.append((i * n + (p[ok] + i + 1)) * n_windows + w[ok])
    return np.sort(np.concatenate(codes))


@pytest.mark.parametrize("n", [40, 200])
def test_the_gridded_coarse_pass_finds_the_all_pairs_candidates(n):
    from abm import contacts

    cfg = default_config().replace(n_robots=n, arena_scale="density", t_max=700.0,
                                   record_contacts=True)
    sim = Simulation(cfg, 5)
    sim.run()
    data = contacts._Tracks(contacts.robot_tracks(sim.records.trajectory_log, n), sim.t_end)
    grid = np.append(np.arange(0.0, sim.t_end, 2.0), sim.t_end)
    rows = data.grid_index(grid)
    reach = cfg.d_comm + cfg.v * 2.0
    got = contacts._candidates(data, grid, rows, reach)
    want = _all_pairs_candidates(data, grid, rows, reach)
    assert len(want) > 100 and np.array_equal(got, want)
    # one grid instant at a time: every window meets a chunk's edge
    assert np.array_equal(contacts._candidates(data, grid, rows, reach, points=1), want)
    # the spans (found chunk by chunk, then joined) are the runs of the candidates
    n_windows = len(grid) - 1
    first, last = contacts._runs(want, 1, n_windows)
    # ... whether the candidates come from the compiled loop (abm/compiled.py) or numpy
    # (in time order, then pair order, from the compiled joins: sorted here)
    for points, packed_max, compiled in ((1, contacts._PACKED_MAX, True),
                                         (3 * n, contacts._PACKED_MAX, True),
                                         (8192, contacts._PACKED_MAX, True),
                                         (8192, contacts._PACKED_MAX, False),
                                         (8192, 0, False)):  # 0: an argsort, keys not packed
        with pytest.MonkeyPatch.context() as patch:
            patch.setattr(contacts, "_PACKED_MAX", packed_max)
            pair, w0, w1 = contacts._spans(data, grid, rows, reach, points, compiled)
        if compiled:
            order = np.argsort(pair * n_windows + w0)
            assert not np.array_equal(order, np.arange(len(order)))
            pair, w0, w1 = pair[order], w0[order], w1[order]
        assert np.array_equal(pair * n_windows + w0, want[first])
        assert np.array_equal(pair * n_windows + w1 - 1, want[last])


@settings(max_examples=200, deadline=None)
@given(scenes)
def test_the_compiled_buckets_are_the_numpy_buckets(scene):
    # the cell keys (clipped far points included) and their stable order: the same
    # grid as numpy's floor, clip and stable argsort build, ties in input order
    # (sorted by counting in the swarm's arena, by merge sort past the far-off point)
    seed, n, spread, _, cell = scene
    x, y = _points(seed, n, spread)
    x = np.concatenate([x, x[: n // 2]])  # points sharing a cell, in input order
    y = np.concatenate([y, y[: n // 2]])
    near = np.abs(x) < 1e3  # without the far-off point: the counting sort
    for px, py in ((x, y), (x[near], y[near])):
        grid = spatial.CellGrid(px, py, cell)
        keys = grid._keys(grid._coord(px), grid._coord(py))
        order = np.argsort(keys, kind="stable")
        assert grid.keys.tolist() == keys[order].tolist()
        assert grid.ids.tolist() == order.tolist()
