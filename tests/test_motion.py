"""Kinematics (docs/model.md §2): closed-form segments against brute force and theory."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from abm import motion
from abm.config import default_config
from abm.motion import H0, KIND, ROTATE, STRAIGHT, T0, T1, VX, VY, X0, Y0, Arena, W

CFG = default_config()
ARENA = Arena.from_config(CFG)
V, OMEGA = CFG.v, CFG.omega


def random_walk(seed: int, n_steps: int = 30, x: float = 0.0, y: float = 0.0):
    rng = np.random.default_rng(seed)
    turns = motion.wrapped_cauchy(rng.random(n_steps), CFG.crw_rho)
    runs = motion.run_durations(rng, n_steps, CFG.crw_sigma, CFG.crw_alpha)
    return motion.walk(0.0, x, y, rng.uniform(-math.pi, math.pi), turns, runs, V, OMEGA)


def integrate_wheels(seg: np.ndarray, dt: float = 1e-4):
    """Euler-integrate a differential drive given each segment's wheel commands."""
    x, y, h = seg[0, X0], seg[0, Y0], seg[0, H0]
    ends = []
    half_base = CFG.wheel_base / 2.0
    for row in seg:
        if row[KIND] == ROTATE:
            right = math.copysign(V, row[W]) if row[W] else 0.0
            left = -right
        else:
            left = right = V
        lin = 0.5 * (left + right)
        ang = (right - left) / (2.0 * half_base)
        steps = int(round((row[T1] - row[T0]) / dt))
        rest = (row[T1] - row[T0]) - steps * dt
        for step_dt in [dt] * steps + [rest]:
            x += lin * math.cos(h) * step_dt
            y += lin * math.sin(h) * step_dt
            h += ang * step_dt
        ends.append((x, y, h))
    return np.array(ends)


def analytic_ends(seg: np.ndarray) -> np.ndarray:
    dt = seg[:, T1] - seg[:, T0]
    return np.column_stack([seg[:, X0] + seg[:, VX] * dt, seg[:, Y0] + seg[:, VY] * dt,
                            seg[:, H0] + seg[:, W] * dt])


def test_walk_positions_agree_with_brute_force_integration():
    seg = random_walk(1, n_steps=12)
    brute = integrate_wheels(seg)
    exact = analytic_ends(seg)
    # Euler on a straight line is exact; only the heading carries O(dt) error
    assert np.abs(brute[:, :2] - exact[:, :2]).max() < 2e-4
    assert np.abs(motion.wrap_angle(brute[:, 2] - exact[:, 2])).max() < 1e-3


def test_go_via_reaches_each_waypoint_and_matches_integration():
    seg = motion.go_via(3.0, 0.1, -0.2, 2.5, [(-2.6, 0.1), (0.05, 0.2)], V, OMEGA)
    exact = analytic_ends(seg)
    assert exact[1, :2] == pytest.approx((-2.6, 0.1), abs=1e-12)
    assert exact[3, :2] == pytest.approx((0.05, 0.2), abs=1e-12)
    brute = integrate_wheels(seg)
    assert np.abs(brute[:, :2] - exact[:, :2]).max() < 2e-4
    # each rotation is the shortest one
    assert np.all(np.abs(seg[[0, 2], W] * (seg[[0, 2], T1] - seg[[0, 2], T0])) <= math.pi + 1e-12)


def test_segments_are_contiguous_in_time_and_space():
    seg = random_walk(2)
    assert np.allclose(seg[1:, T0], seg[:-1, T1])
    ends = analytic_ends(seg)
    assert np.allclose(seg[1:, X0], ends[:-1, 0]) and np.allclose(seg[1:, Y0], ends[:-1, 1])
    assert np.allclose(motion.wrap_angle(seg[1:, H0] - ends[:-1, 2]), 0.0, atol=1e-9)


def inside_changes(seg: np.ndarray, dt: float):
    """Area-membership changes found by sampling positions every ``dt``."""
    times = np.arange(seg[0, T0], seg[-1, T1], dt)
    x, y = motion.positions(seg, times)
    area = ARENA.area_of(x, y)
    k = np.flatnonzero(area[1:] != area[:-1])
    return times[k], times[k + 1], area[k], area[k + 1]


@pytest.mark.parametrize("seed", range(6))
def test_crossing_times_agree_with_dense_time_sampling(seed):
    # walks that start at the nest's edge or near a source cross areas often
    start = [(0.25, 0.1), (-2.3, 0.05), (2.6, -0.2)][seed % 3]
    seg = random_walk(10 + seed, n_steps=60, x=start[0], y=start[1])
    split, areas, crossings = motion.split_at_crossings(seg, ARENA)
    dt = 1e-3
    lo, hi, before, after = inside_changes(seg, dt)
    assert len(crossings) == len(lo) > 0
    assert np.all(crossings.t >= lo - 1e-12) and np.all(crossings.t <= hi + 1e-12)
    assert np.array_equal(crossings.entering, after != motion.NO_AREA)
    assert np.array_equal(crossings.area, np.where(crossings.entering, after, before))
    # the split pieces tile the same span and each lies in one area
    assert np.allclose(split[1:, T0], split[:-1, T1])
    for row, area in zip(split, areas, strict=True):
        ts = np.linspace(row[T0], row[T1], 7)[1:-1]
        x = row[X0] + row[VX] * (ts - row[T0])
        y = row[Y0] + row[VY] * (ts - row[T0])
        assert np.all(ARENA.area_of(x, y) == area)


@pytest.mark.parametrize("seed", range(4))
def test_first_entry_is_the_first_sampled_source_entry(seed):
    seg = random_walk(40 + seed, n_steps=80, x=-2.2, y=0.3)
    after = float(seg[len(seg) // 4, T0])
    found = motion.first_entry(seg, ARENA, (motion.SOURCE_A, motion.SOURCE_B), after=after)
    lo, hi, _, new_area = inside_changes(seg, 1e-3)
    entries = (new_area > 0) & (hi > after)
    if not entries.any():
        assert found is None
        return
    k = np.flatnonzero(entries)[0]
    assert found is not None
    t, area, x, y = found
    assert lo[k] - 1e-12 <= t <= hi[k] + 1e-12
    assert area == new_area[k]
    assert math.hypot(x - ARENA.centres[area, 0], y - ARENA.centres[area, 1]) == pytest.approx(
        ARENA.radius, abs=1e-9)


def test_segment_entry_exact_instant_and_rejections():
    # straight along x towards source A's centre from x = -1: enters at x = -2.2
    row = np.array([5.0, 100.0, -1.0, 0.0, math.pi, -V, 0.0, 0.0, STRAIGHT])
    cx, cy = ARENA.centres[motion.SOURCE_A]
    assert motion.segment_entry(row, cx, cy, 0.3) == pytest.approx(5.0 + 1.2 / V, abs=1e-9)
    # moving away, or a segment too short, never enters
    away = row.copy()
    away[VX] = V
    assert math.isinf(motion.segment_entry(away, cx, cy, 0.3))
    short = row.copy()
    short[T1] = 5.0 + 1.0 / V
    assert math.isinf(motion.segment_entry(short, cx, cy, 0.3))
    # standing on the edge (the previous segment ended there) is not a new entry
    edge = row.copy()
    edge[X0] = -2.2
    assert math.isinf(motion.segment_entry(edge, cx, cy, 0.3))


def test_recorded_trajectories_never_exceed_v_or_omega():
    from tests.conftest import recorded_run

    seg = recorded_run(3, t_max=1500.0)["segments"]
    dt = seg.t1 - seg.t0
    dist = np.hypot(seg.x1 - seg.x0, seg.y1 - seg.y0)
    turn = (seg.heading1 - seg.heading0).abs()
    straight = seg.kind == "straight"
    assert (dist[straight] / dt[straight]).max() <= V * (1 + 1e-9)
    assert (dist[straight] / dt[straight]).min() >= V * (1 - 1e-9)
    assert (turn[~straight] / dt[~straight]).max() <= OMEGA * (1 + 1e-9)
    assert dist[~straight].max() < 1e-12 and turn[straight].max() < 1e-12
    # and sampled across segment boundaries, for a few robots
    from analysis.trajectories import positions_of

    times = np.arange(0.0, 1500.0, 0.05)
    for robot in (0, 17, 42):
        x, y = positions_of(seg, robot, times)
        speed = np.hypot(np.diff(x), np.diff(y)) / 0.05
        assert speed.max() <= V * (1 + 1e-6)


def test_wrapped_cauchy_has_mean_resultant_length_rho():
    rng = np.random.default_rng(5)
    theta = motion.wrapped_cauchy(rng.random(400_000), 0.5)
    assert np.all(np.abs(theta) <= math.pi)
    assert np.mean(np.cos(theta)) == pytest.approx(0.5, abs=0.005)
    assert abs(np.mean(np.sin(theta))) < 0.005


def test_run_durations_gaussian_and_cauchy_scales():
    rng = np.random.default_rng(6)
    gauss = motion.run_durations(rng, 400_000, 2.0, 2.0)
    assert gauss.mean() == pytest.approx(2.0 * math.sqrt(2 / math.pi), rel=0.01)
    # alpha = 1 is a Cauchy law of scale sigma / sqrt(2): median |X| equals the scale
    cauchy = motion.run_durations(rng, 400_000, 2.0, 1.0)
    assert np.median(cauchy) == pytest.approx(2.0 / math.sqrt(2), rel=0.02)
    # alpha slightly below 2 is close to the Gaussian law (continuity of the family)
    near = motion.run_durations(rng, 400_000, 2.0, 1.999)
    assert np.median(near) == pytest.approx(np.median(gauss), rel=0.02)


def crw_msd(n: np.ndarray, rho: float, mean_l: float, mean_l2: float) -> np.ndarray:
    """Mean squared displacement after n correlated-random-walk steps."""
    k = np.arange(1, n.max())
    out = []
    for m in n:
        kk = k[k < m]
        out.append(m * mean_l2 + 2 * mean_l**2 * np.sum((m - kk) * rho**kk))
    return np.array(out)


def test_explorer_msd_per_step_matches_correlated_random_walk():
    rng = np.random.default_rng(7)
    walkers, steps = 6000, 40
    sq = np.zeros(steps)
    for _ in range(walkers):
        turns = motion.wrapped_cauchy(rng.random(steps), CFG.crw_rho)
        runs = motion.run_durations(rng, steps, CFG.crw_sigma, CFG.crw_alpha)
        seg = motion.walk(0.0, 0.0, 0.0, 0.0, turns, runs, V, OMEGA)
        ends = analytic_ends(seg)[1::2]
        sq += ends[:, 0] ** 2 + ends[:, 1] ** 2
    msd = sq / walkers
    mean_l = V * CFG.crw_sigma * math.sqrt(2 / math.pi)
    mean_l2 = (V * CFG.crw_sigma) ** 2
    n = np.array([1, 5, 10, 20, 40])
    predicted = crw_msd(n, CFG.crw_rho, mean_l, mean_l2)
    assert msd[n - 1] == pytest.approx(predicted, rel=0.05)
    # an uncorrelated walk (rho = 0) would be far off at 40 steps
    assert msd[-1] > 1.5 * crw_msd(np.array([40]), 0.0, mean_l, mean_l2)[0]


def test_engine_warmup_msd_in_time_matches_crw_diffusion():
    """The engine's blind warm-up walk: MSD(t) of 1000 robots against the CRW law."""
    from abm.simulation import Simulation

    cfg = default_config().replace(n_robots=1000, t_max=200.0, t_warmup=200.0)
    sim = Simulation(cfg, seed=11)
    sim.run()
    x0, y0, _ = sim.initial_poses
    t = 200.0
    x, y = sim.swarm.positions(t)
    msd = np.mean((x - x0) ** 2 + (y - y0) ** 2)
    # renewal approximation: n(t) = t / E[step time] steps of the CRW law
    rng = np.random.default_rng(0)
    mean_turn = np.mean(np.abs(motion.wrapped_cauchy(rng.random(10**6), CFG.crw_rho)))
    mean_step = mean_turn / OMEGA + CFG.crw_sigma * math.sqrt(2 / math.pi)
    mean_l = V * CFG.crw_sigma * math.sqrt(2 / math.pi)
    mean_l2 = (V * CFG.crw_sigma) ** 2
    n = t / mean_step
    lo = crw_msd(np.array([int(n)]), CFG.crw_rho, mean_l, mean_l2)[0]
    hi = crw_msd(np.array([int(n) + 1]), CFG.crw_rho, mean_l, mean_l2)[0]
    predicted = lo + (hi - lo) * (n - int(n))
    assert msd == pytest.approx(predicted, rel=0.1)


def test_swarm_positions_agree_with_each_robots_plan_at_any_time_order():
    from abm.simulation import Simulation

    sim = Simulation(default_config().replace(t_max=600.0), 2)
    sim.run()
    rng = np.random.default_rng(0)
    plans = sim.swarm.plans
    start = max(p[0, T0] for p in plans)
    for t in np.concatenate((np.sort(rng.uniform(start, 600.0, 50)), rng.uniform(start, 600, 20))):
        x, y = sim.swarm.positions(float(t))
        for r in (0, 13, 49):
            px, py, _ = sim.swarm.pose(r, float(t))
            assert (x[r], y[r]) == pytest.approx((px, py), abs=1e-12)


def test_first_entry_finds_a_source_larger_than_the_nest():
    # the cheap bounding-square test uses each area's own radius: a run that stays farther
    # than the nest's radius from source A's centre still enters A's disc of radius 1
    arena = Arena([(0.0, 0.0), (-2.5, 0.0), (2.5, 0.0)], [0.3, 1.0, 0.3])
    seg = np.array([
        [0.0, 1.0, -1.2, 0.0, math.pi, 0.0, 0.0, 0.0, ROTATE],
        [1.0, 5.0, -1.2, 0.0, math.pi, -V, 0.0, 0.0, STRAIGHT],
    ])
    found = motion.first_entry(seg, arena, (motion.SOURCE_A, motion.SOURCE_B), after=0.0)
    assert found is not None
    t, area, x, y = found
    assert area == motion.SOURCE_A
    assert x == pytest.approx(-1.5, abs=1e-9) and y == 0.0
    assert t == pytest.approx(1.0 + 0.3 / V, abs=1e-9)


# ------------------------------------------------------------ compiled loops (abm/compiled.py)
walk_inputs = st.tuples(
    st.integers(0, 2**32 - 1), st.integers(1, 60), st.floats(0.0, 1e4),
    st.floats(-3.0, 3.0), st.floats(-3.0, 3.0), st.floats(-math.pi, math.pi),
    st.floats(0.0, 0.99))


@settings(max_examples=150, deadline=None)
@given(walk_inputs)
def test_the_compiled_walk_is_the_numpy_walk_to_the_bit(case):
    seed, n, t, x, y, h, rho = case
    rng = np.random.default_rng(seed)
    turns = motion.wrapped_cauchy(rng.random(n), rho)
    turns[rng.random(n) < 0.1] = 0.0  # turns of zero: no rotation, sign 0
    runs = motion.run_durations(rng, n, CFG.crw_sigma, CFG.crw_alpha)
    want = motion.walk_reference(t, x, y, h, turns, runs, V, OMEGA)
    got = motion.walk(t, x, y, h, turns, runs, V, OMEGA)
    assert got.shape == want.shape and np.array_equal(got, want)


@settings(max_examples=300, deadline=None)
@given(st.integers(0, 2**32 - 1), st.floats(0.0, 300.0), st.floats(0.0, 600.0),
       st.sampled_from([(1,), (2,), (1, 2), (0, 1, 2), (2, 1)]))
def test_the_compiled_first_entry_is_the_numpy_one_to_the_bit(seed, after, span, areas):
    # walks from around the arena, often crossing the nest and the sources
    rng = np.random.default_rng(seed)
    x, y = rng.uniform(-3.0, 3.0, 2)
    seg = random_walk(seed % 1000, n_steps=int(rng.integers(1, 48)), x=x, y=y)
    before = after + span if span < 500.0 else math.inf
    want = motion.first_entry_reference(seg, ARENA, areas, after=after, before=before)
    got = motion.first_entry(seg, ARENA, areas, after=after, before=before)
    assert got == want


def test_the_compiled_first_entry_finds_what_the_reference_finds_on_many_walks():
    found = 0
    for seed in range(400):
        rng = np.random.default_rng(seed)
        seg = random_walk(seed, n_steps=48, x=float(rng.uniform(-2.5, 2.5)),
                          y=float(rng.uniform(-1.0, 1.0)))
        want = motion.first_entry_reference(seg, ARENA, (0, 1, 2), after=0.0)
        assert motion.first_entry(seg, ARENA, (0, 1, 2), after=0.0) == want
        found += want is not None
    assert found > 100  # most of these walks enter an area: the exact path is exercised


# --------------------------------------------------------------------------------------
# the same runs on every machine: the C library's transcendental functions
# --------------------------------------------------------------------------------------
@pytest.mark.parametrize("rho", [0.0, 0.5, 0.9])
def test_turn_angles_and_headings_are_the_c_librarys_values(rho):
    """numpy's own sin, cos, tan and arctan loops use a vector library on processors with
    AVX-512 and differ there in the last bit from the C library; the engine's come from
    the C library (``math``) on every machine, or a seed's run would depend on it."""
    from abm import compiled, streams

    u = np.random.default_rng(3).random(2000)
    k = (1.0 - rho) / (1.0 + rho)
    want = [2.0 * math.atan(k * math.tan(math.pi * (v - 0.5))) for v in u.tolist()]
    assert motion.wrapped_cauchy(u, rho).tolist() == want
    assert motion.wrapped_cauchy(u.reshape(40, 50), rho).ravel().tolist() == want
    a = np.random.default_rng(4).uniform(-40.0, 40.0, 2000)
    c, s = compiled.cos_sin(a)
    assert c.tolist() == [math.cos(v) for v in a.tolist()]
    assert s.tolist() == [math.sin(v) for v in a.tolist()]
    # the walk's rows, and the uniform points of an area
    turns = motion.wrapped_cauchy(u[:30], rho)
    seg = motion.walk(1.0, 0.2, -0.1, 0.3, turns, u[30:60] * 4.0, V, OMEGA)
    heading = 0.3 + np.cumsum(turns)
    assert seg[1::2, VX].tolist() == [V * math.cos(h) for h in heading.tolist()]
    assert seg[1::2, VY].tolist() == [V * math.sin(h) for h in heading.tolist()]
    points = streams.DiscPoints(np.random.default_rng(5))
    draws = np.random.default_rng(5).random((2, streams._BLOCK))
    for i in range(streams._BLOCK):
        r, angle = math.sqrt(draws[0, i]), math.pi * (2.0 * draws[1, i] - 1.0)
        assert points.next() == (r * math.cos(angle), r * math.sin(angle))


@pytest.mark.parametrize("alpha", [1.1, 1.5, 1.9])
def test_levy_run_durations_are_the_c_librarys_values(alpha):
    """The Chambers-Mallows-Stuck variates of a Levy walk with the C library's sin, cos
    and pow (numpy's power loop uses the vector library on AVX-512 processors)."""
    c = CFG.crw_sigma / math.sqrt(2.0)
    rng = np.random.default_rng(6)
    vv = rng.uniform(-math.pi / 2, math.pi / 2, 500)
    ww = rng.exponential(1.0, 500)
    want = [abs(c * (math.sin(alpha * v) / math.pow(math.cos(v), 1.0 / alpha)
                     * math.pow(math.cos((1.0 - alpha) * v) / w, (1.0 - alpha) / alpha)))
            for v, w in zip(vv.tolist(), ww.tolist(), strict=True)]
    got = motion.run_durations(np.random.default_rng(6), 500, CFG.crw_sigma, alpha)
    assert got.tolist() == want


def test_a_run_calls_none_of_numpys_transcendental_functions(monkeypatch):
    """Seeded runs of every kind (walks, Levy walks, homing, loops, games, avoidance)
    never call numpy's sin, cos, tan, arctan, arctan2, exp, log or power, whose values
    depend on the processor (the guard behind the golden baseline holding on every
    machine)."""
    from abm.simulation import Simulation

    called = []

    def forbidden(name):
        def call(*args, **kwargs):
            called.append(name)
            raise AssertionError(f"the engine called numpy.{name}")
        return call

    configs = [CFG.replace(t_max=900.0, game="spatial", p_s=0.01, t_warmup=100.0),
               CFG.replace(t_max=900.0, crw_alpha=1.5, t_warmup=100.0),
               CFG.replace(t_max=900.0, game="category", r0=0.3, p_s=0.01, t_warmup=100.0),
               CFG.replace(t_max=200.0, avoidance=True, t_warmup=50.0)]
    for config in configs:  # compiled before numpy's functions are taken away
        Simulation(config, 2).run()
    for name in ("sin", "cos", "tan", "arctan", "arctan2", "exp", "log", "power"):
        monkeypatch.setattr(np, name, forbidden(name))
    for config in configs:
        sim = Simulation(config, 1)
        sim.run()
        assert sim.finished
    assert called == []


@settings(max_examples=300, deadline=None)
@given(st.integers(0, 2**31 - 1), st.integers(1, 12), st.booleans())
def test_the_compiled_go_via_is_go_via_rows_to_the_bit(seed, n, with_pauses):
    """compiled.go_via (a loop plan's segments) against the row tuples of go_via_rows:
    waypoints in any direction, repeated ones (no distance, no turn), pauses or none."""
    from abm import compiled

    rng = np.random.default_rng(seed)
    points = [tuple(p) for p in rng.uniform(-3.0, 3.0, (n, 2)).tolist()]
    if n > 2:
        points[2] = points[1]  # a waypoint where the robot already stands
    pauses = rng.choice([0.0, 0.5, 3.0], n).tolist() if with_pauses else None
    t, x, y, h = rng.uniform(0.0, 1e4), *rng.uniform(-3.0, 3.0, 2), rng.uniform(-4.0, 4.0)
    want = np.array(motion.go_via_rows(t, x, y, h, points, V, OMEGA, pauses))
    dists, qx, qy = [], x, y
    for px, py in points:
        dists.append(math.hypot(px - qx, py - qy))
        qx, qy = px, py
    got = compiled.go_via(t, x, y, h, np.array([p[0] for p in points]),
                          np.array([p[1] for p in points]), np.array(dists),
                          np.array(pauses if pauses is not None else []), V, OMEGA)
    assert got.shape == want.shape and got.tobytes() == want.tobytes()


@settings(max_examples=200, deadline=None)
@given(st.integers(0, 2**31 - 1), st.floats(0.05, 1.5), st.sampled_from([-math.inf, 5.0]))
def test_the_compiled_segment_entries_are_segment_entry_to_the_bit(seed, radius, after):
    """compiled.segment_entries against segment_entry row by row (and the entry point as
    the behaviour computes it), on walks past and through a disc."""
    from abm import compiled

    rng = np.random.default_rng(seed)
    seg = random_walk(seed % 1000, 40, *rng.uniform(-1.0, 1.0, 2))
    cx, cy = rng.uniform(-1.0, 1.0, 2).tolist()
    for first, step in ((1, 2), (0, 1), (3, 4)):
        te, ex, ey = compiled.segment_entries(seg, first, step, cx, cy, radius, after,
                                              motion.EDGE_EPS_S)
        rows = seg[first::step].tolist()
        assert len(te) == len(rows)
        for row, t_k, x_k, y_k in zip(rows, te.tolist(), ex.tolist(), ey.tolist(),
                                      strict=True):
            want = motion.segment_entry(row, cx, cy, radius, after=after)
            if not want < row[T1]:
                assert t_k == math.inf
                continue
            s = want - row[T0]
            assert (t_k, x_k, y_k) == (want, row[X0] + row[VX] * s, row[Y0] + row[VY] * s)


@settings(max_examples=300, deadline=None)
@given(st.floats(-1e6, 1e6, allow_nan=False) | st.sampled_from(
    [math.pi, -math.pi, 3 * math.pi, -3 * math.pi, 0.0, -0.0, 2 * math.pi, 1e-300]))
def test_the_float_wrap_is_wrap_angle_to_the_bit(a):
    wrapped = motion.wrap_float(a)
    assert isinstance(wrapped, float)
    assert math.copysign(1.0, wrapped) == math.copysign(1.0, float(motion.wrap_angle(a)))
    assert wrapped == float(motion.wrap_angle(a))
    assert -math.pi <= wrapped <= math.pi


@settings(max_examples=200, deadline=None)
@given(starts=st.lists(st.floats(0.0, 100.0), min_size=1, max_size=12),
       t=st.floats(-10.0, 120.0), at_a_start=st.booleans())
def test_the_compiled_cut_is_the_numpy_cut(starts, t, at_a_start):
    # plans with zero-length rows, cut before, inside, at the breakpoints and after
    t0 = np.sort(np.array(starts))
    seg = np.zeros((len(t0), 9))
    seg[:, T0] = t0
    seg[:, T1] = np.append(t0[1:], t0[-1] + 5.0)
    seg[:, X0] = np.arange(len(t0))
    if at_a_start:
        t = float(t0[len(t0) // 2])
    got, want = motion.cut(seg, t), motion.cut_reference(seg, t)
    assert got.shape == want.shape and np.array_equal(got, want)
    assert not np.shares_memory(got, seg)
