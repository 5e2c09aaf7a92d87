"""Foraging's hot paths in compiled code against the Python they replace: a committed
robot's chained loop plan in one call (``compiled.loop_rounds``), a nest visit's read in
one call (``compiled.nest_read``), and what they are built on: Python's ``math.hypot`` in
compiled code (``compiled.py_hypot``) and the visit points in arrays
(``streams.AheadDiscPoints``)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from abm import compiled, streams
from abm.behaviour import Foraging
from abm.config import default_config
from abm.interactions import NestCommunication
from abm.simulation import Simulation, result_of


def python_hypots(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    return np.fromiter(map(math.hypot, x.tolist(), y.tolist()), float, len(x))


@pytest.mark.parametrize("scale", [1e-3, 1.0, 5.0, 1e12, 1e-250, 1e300])
def test_py_hypot_is_pythons_hypot_to_the_bit(scale):
    """The C library's ``hypot`` (Numba's) differs from Python's in the last bit in
    about 0.6 % of pairs; ``py_hypot`` in none, over 400000 pairs a scale."""
    rng = np.random.default_rng(int(-math.log10(scale) * 7) % 1000)
    x = (rng.random(400_000) - 0.5) * scale
    y = (rng.random(400_000) - 0.5) * scale * rng.random(400_000)  # (all ratios of the two)
    assert compiled.py_hypots(x, y).tolist() == python_hypots(x, y).tolist()
    assert compiled.py_hypots(y, x).tolist() == python_hypots(y, x).tolist()


def test_py_hypot_over_the_exponents_and_the_special_values():
    rng = np.random.default_rng(3)
    n = 400_000
    for low, high in ((-1021, 1023), (-1074, -1021)):  # normal, then subnormal, largest
        e = rng.integers(low, high, n)
        x = np.ldexp(rng.random(n) + 0.5, e)
        y = np.ldexp(rng.random(n) + 0.5, e - rng.integers(0, 60, n))
        assert compiled.py_hypots(x, y).tolist() == python_hypots(x, y).tolist()
    special = [0.0, -0.0, 5e-324, 2.2250738585072014e-308, 1.0, 1.7976931348623157e308,
               math.inf, -math.inf]
    x = np.array([a for a in special for _ in special])
    y = np.array([b for _ in special for b in special])
    assert compiled.py_hypots(x, y).tolist() == python_hypots(x, y).tolist()
    got = compiled.py_hypots(np.array([math.nan, 1.0, math.nan]),
                             np.array([1.0, math.nan, math.inf]))
    assert math.isnan(got[0]) and math.isnan(got[1]) and got[2] == math.inf


@settings(max_examples=300, deadline=None)
@given(st.floats(allow_nan=False), st.floats(allow_nan=False))
def test_py_hypot_of_any_two_floats(x, y):
    assert compiled.py_hypot(x, y) == math.hypot(x, y)


def test_visit_points_in_arrays_are_the_disc_points():
    """``AheadDiscPoints`` draws the points of ``DiscPoints`` at the same places of the
    generator's stream, however far ahead it draws; ``tell`` and ``seek`` as there."""
    a = streams.DiscPoints(np.random.default_rng(9))
    b = streams.AheadDiscPoints(np.random.default_rng(9))
    pick = np.random.default_rng(10)
    furthest = 0  # (a seek goes back at most 200 draws from the furthest drawn)
    for _ in range(4000):
        furthest = max(furthest, a.tell())
        what = pick.integers(4)
        if what == 0:
            assert b.next() == a.next()
        elif what == 1:
            b.ahead(int(pick.integers(1, 700)))
        elif what == 2:  # a compiled loop's draws: read the buffers, move the index
            b.ahead(40)
            i = int(b.state[0])
            got = list(zip(b.xs[i:i + 40].tolist(), b.ys[i:i + 40].tolist(), strict=True))
            assert got == [a.next() for _ in range(40)]
            b.state[0] = i + 40
        else:
            at = a.tell()
            assert b.tell() == at
            back = max(0, furthest - int(pick.integers(0, 200)))
            a.seek(back)
            b.seek(back)
    assert b.tell() == a.tell() and b.next() == a.next()
    with pytest.raises(ValueError, match="block before the next draw"):
        b.seek(b.tell() - 800)


def test_loop_rounds_against_the_python_rounds():
    """One call of ``compiled.loop_rounds`` on chosen draws: the rounds stop at the first
    read, the rows are ``go_via``'s with Python's leg lengths, the entries
    ``segment_entries``', and both streams move on by what the rounds drew."""
    points = streams.AheadDiscPoints(np.random.default_rng(1))
    reads = streams.AheadUniforms(np.random.default_rng(2))
    points.ahead(60)
    reads.ahead(30)
    reads.buf[:4] = (0.9, 0.5, 0.31, 0.2)  # the fourth round reads, at p_read 0.3
    discs = np.array([[0.0, 0.0, 0.5], [-2.5, 0.4, 0.5], [2.5, 0.0, 0.4]])
    out = np.empty((30, 7))
    t, x, y, h, v, omega = 100.0, 0.1, -0.2, 2.0, 0.1, 2.0
    i0 = int(points.state[0])
    seg, k, read = compiled.loop_rounds(t, x, y, h, discs, 1, points.xs, points.ys,
                                        points.state, reads.buf, reads.state, 0.3, 30, v,
                                        omega, 1e-9, out)
    assert (k, read) == (4, True)
    assert int(points.state[0]) == i0 + 8 and int(reads.state[0]) == 4
    px, py = [], []
    for q in range(k):
        for j, row in ((2 * q, discs[1]), (2 * q + 1, discs[0])):
            px.append(float(row[0] + row[2] * points.xs[i0 + j]))
            py.append(float(row[1] + row[2] * points.ys[i0 + j]))
    qx, qy = [x, *px[:-1]], [y, *py[:-1]]
    dist = [math.hypot(a - c, b - d) for a, b, c, d in zip(px, py, qx, qy, strict=True)]
    want = compiled.go_via(t, x, y, h, np.array(px), np.array(py), np.array(dist),
                           np.empty(0), v, omega)
    assert seg.tolist() == want.tolist()
    te, ex, ey = compiled.segment_entries(want, 1, 4, -2.5, 0.4, 0.5, -math.inf, 1e-9)
    assert out[:k, compiled.ROUND_TE].tolist() == te.tolist()
    assert out[:k, compiled.ROUND_EX].tolist() == ex.tolist()
    assert out[:k, compiled.ROUND_T0].tolist() == want[0::4, 0].tolist()
    assert out[:k, compiled.ROUND_OUT_T1].tolist() == want[1::4, 1].tolist()
    assert out[:k, compiled.ROUND_SX].tolist() == px[0::2]
    assert np.isfinite(te).all()  # every outward run enters its source
    # no reads (p_read negative): the most rounds, no nest draws
    seg, k, read = compiled.loop_rounds(t, x, y, h, discs, 2, points.xs, points.ys,
                                        points.state, reads.buf, reads.state, -1.0, 30, v,
                                        omega, 1e-9, out)
    assert (k, read, len(seg)) == (30, False, 120) and int(reads.state[0]) == 4


def _counted(calls: dict[str, int], name: str, real):
    def counted(*args):
        calls[name] += 1
        return real(*args)
    return counted


@pytest.mark.parametrize("opts, seed", [
    (dict(), 1),
    (dict(game="classic", p_s=0.005, message_loss=0.3, t_max=3000.0,
          stop_at_convergence=False), 2),
    (dict(game="spatial", p_s=0.005, area_detection_noise=0.3, t_max=3000.0,
          stop_at_convergence=False), 3),
    (dict(game="category", p_s=0.002, r0=0.2, p_sigma=0.0, t_max=6000.0), 4),
    (dict(game="category", p_s=0.005, area_detection_noise=0.3, t_max=3000.0), 5),
    (dict(game="classic", p_s=0.005, source_capacity=40.0, t_max=3000.0,
          stop_at_convergence=False), 6),
    (dict(p_sigma=0.1, p_alpha=0.0005, t_warmup=400.0, t_max=4000.0), 7),
    (dict(game="spatial", p_s=0.005, interaction="per_step", t_max=4000.0,
          stop_at_convergence=False), 8),
    (dict(game="category", p_s=0.01, source_events=[
        {"t": 800.0, "action": "remove", "source": "B"}], t_max=2000.0), 9),
    (dict(game="spatial", p_s=0.005, n_robots=300, arena_scale="density", p_sigma=0.1,
          message_loss=0.2, t_max=600.0, stop_at_convergence=False), 10),  # the index
    (dict(p_sigma=0.2, sender_anywhere=True, failure_fraction=0.3, failure_at=500.0,
          t_max=3000.0), 11),
    (dict(game="spatial", p_s=0.01, avoidance=True, t_max=1500.0), 12),
    (dict(game="category", p_s=0.005, record_trajectories=True, p_alpha=0.001,
          t_max=3000.0), 13),
    (dict(p_sigma=0.1, p_alpha=0.002, t_max=5000.0), 14),  # abandonments cut plans
])
@pytest.mark.parametrize("arrivals", [True, False])
def test_compiled_foraging_gives_the_runs_of_the_python(opts, seed, arrivals):
    """The same run with every nest arrival of a committed robot in one compiled call
    (``compiled.nest_arrival``, where it covers the options), or (``arrivals`` False)
    every chained loop plan drawn by ``compiled.loop_rounds`` and every nest read by
    ``compiled.nest_read`` (``nest_read_grid`` above 150 robots), and with all of it in
    Python (``Foraging.COMPILED_ROUNDS``, ``NestCommunication.COMPILED_READS`` off): the
    same tables to the bit and the same event count, under the options they read (reads,
    lost messages, missed entries, source visits checked, the warm-up, per-step reading,
    a source removed, cross-inhibition, senders anywhere, failures, abandonments), and
    those that keep the nest arrival in Python (avoidance, trajectories, the index)."""
    calls = {"loop_rounds": 0, "nest_read": 0, "nest_read_grid": 0, "nest_arrival": 0}
    runs = []
    for on in (True, False):
        with pytest.MonkeyPatch.context() as patch:
            patch.setattr(Foraging, "COMPILED_ROUNDS", on)
            patch.setattr(Foraging, "COMPILED_ARRIVALS", on and arrivals)
            patch.setattr(NestCommunication, "COMPILED_READS", on)
            if on:
                for name in calls:
                    patch.setattr(compiled, name, _counted(calls, name, getattr(compiled, name)))
            sim = Simulation(default_config().replace(**opts), seed)
            sim.run()
            runs.append(result_of(sim))
    fast, slow = runs
    big = opts.get("n_robots", 50) > 150
    per_step = opts.get("interaction") == "per_step"
    fused = arrivals and not (big or per_step or opts.get("avoidance")
                              or opts.get("record_trajectories"))
    assert (calls["nest_arrival"] > 100) == fused
    # (avoidance manoeuvres replace most plans before their end)
    assert calls["loop_rounds"] + calls["nest_arrival"] > (10 if opts.get("avoidance") else 100)
    reads = calls["nest_read_grid" if big else "nest_read"]
    if per_step:  # (its reads are every step's, in Python)
        assert reads == 0
    elif not fused:
        assert reads > (0 if opts.get("avoidance") else 100)
    assert fast.summary["n_events"] == slow.summary["n_events"]
    for name, table in fast.tables.items():
        if name != "runs":
            assert table.equals(slow.tables[name]), name
