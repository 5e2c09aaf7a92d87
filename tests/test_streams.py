"""Random streams (docs/model.md §2, §11): geometric waiting times and stream independence."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import stats

from abm import compiled
from abm.context import StepClock
from abm.streams import AheadUniforms, SharedUniforms, Streams, Uniforms


def polled_steps(rng: np.random.Generator, p: float, n: int) -> np.ndarray:
    """Brute force: poll a Bernoulli(p) at every control step until it succeeds."""
    out = np.empty(n, dtype=np.int64)
    for i in range(n):
        k = 1
        while rng.random() >= p:
            k += 1
        out[i] = k
    return out


@pytest.mark.parametrize("p", [0.3, 0.02, 0.002])
def test_geometric_waiting_times_reproduce_per_step_polling(p):
    n = 4000 if p < 0.01 else 20000
    u = Uniforms(np.random.default_rng(2))
    waits = np.array([u.steps(p) for _ in range(n)])
    polled = polled_steps(np.random.default_rng(3), p, n)
    assert waits.min() >= 1
    # same law: two-sample KS test and the exact mean 1/p
    assert stats.ks_2samp(waits, polled).pvalue > 1e-3
    assert waits.mean() == pytest.approx(1 / p, rel=4 / math.sqrt(n))
    # survival function (1 - p)^m at a few m
    for m in (1, 5, int(1 / p)):
        assert np.mean(waits > m) == pytest.approx((1 - p) ** m, abs=4 / math.sqrt(n))


def test_geometric_edge_probabilities():
    u = Uniforms(np.random.default_rng(0))
    assert u.steps(0.0) == math.inf
    assert u.steps(1.0) == 1


def test_uniform_index_is_uniform():
    u = Uniforms(np.random.default_rng(4))
    counts = np.bincount([u.index(7) for _ in range(70000)], minlength=7)
    assert stats.chisquare(counts).pvalue > 1e-3


def test_shared_uniforms_are_uniforms_drawn_between_other_draws():
    """The array-buffered uniforms the compiled speaking draws share: the same values as
    ``Uniforms`` at the same places of the generator's stream, whatever is drawn from the
    generator between them; ``tell`` and ``seek`` as there, over the last two blocks."""
    a, b = np.random.default_rng(7), np.random.default_rng(7)
    ua, ub = Uniforms(a), SharedUniforms(b)
    pick = np.random.default_rng(8)
    for _ in range(3000):
        what = pick.integers(4)
        if what == 0:
            assert ub.next() == ua.next()
        elif what == 1:
            assert ub.steps(0.05) == ua.steps(0.05)
        elif what == 2:
            assert int(b.binomial(40, 0.1)) == int(a.binomial(40, 0.1))
        else:
            at = ua.tell()
            assert ub.tell() == at
            back = max(0, at - int(pick.integers(0, 256)))
            ua.seek(back)
            ub.seek(back)
            assert ub.index(9) == ua.index(9)
    assert a.bit_generator.state == b.bit_generator.state
    with pytest.raises(ValueError, match="last two blocks"):
        ub.seek(ub.tell() - 600)


def test_ahead_uniforms_are_uniforms_whenever_their_blocks_are_drawn():
    """The uniforms the compiled category games draw from, their blocks drawn ahead of
    need: the values of ``Uniforms`` on the same generator, drawn in Python or by the
    compiled loops (after ``ahead``), however far ahead and whenever the blocks come."""
    ua, ub = Uniforms(np.random.default_rng(7)), AheadUniforms(np.random.default_rng(7))
    pick = np.random.default_rng(8)
    drawn = 0
    for _ in range(3000):
        what = pick.integers(3)
        if what == 0:
            assert ub.next() == ua.next()
        elif what == 1:
            assert ub.index(7) == ua.index(7)
        else:  # compiled draws, as many as were asked ahead (over a block, at times)
            m = int(pick.integers(0, 600))
            ub.ahead(m)
            assert [compiled._ahead_next(ub.buf, ub.state) for _ in range(m)] == [
                ua.next() for _ in range(m)]
            drawn += m
    assert drawn > 10 * 256


def test_step_clock_places_the_kth_event_on_the_grid():
    clock = StepClock(0.1)
    assert clock.steps_after(200.0) == 2001  # strictly after t
    assert clock.steps_after(200.05) == 2001
    assert clock.time_of(clock.steps_after(0.0)) == pytest.approx(0.1)


def test_streams_are_independent_of_each_other_and_of_the_swarm_size():
    a, b = Streams(5, 10), Streams(5, 50)
    # robot 3's walk does not depend on how many robots the swarm has
    assert np.array_equal(a.walk[3].random(5), b.walk[3].random(5))
    # different robots, different streams
    c = Streams(5, 10)
    assert not np.array_equal(c.walk[3].random(5), c.walk[4].random(5))
    # drawing from one stream never shifts another
    d, e = Streams(5, 10), Streams(5, 10)
    d.speaking.random(1000)
    for _ in range(100):
        d.nest[0].next()
    assert np.array_equal(d.homing[0].rng.random(3), e.homing[0].rng.random(3))
    assert np.array_equal(d.abandonment[0].rng.random(3), e.abandonment[0].rng.random(3))


def test_every_stream_purpose_has_its_own_spawn_key():
    from abm.streams import STREAM_NAMES

    assert len(set(STREAM_NAMES)) == len(STREAM_NAMES)
    s = Streams(1, 3)

    def first_draw(name: str) -> float:
        stream = getattr(s, name)
        if not isinstance(stream, np.random.Generator):
            stream = stream[0]  # per robot: robot 0's
        return float(getattr(stream, "rng", stream).random())

    assert len({first_draw(name) for name in STREAM_NAMES}) == len(STREAM_NAMES)


def test_changing_p_read_leaves_every_walk_and_homing_time_unchanged_until_the_first_read():
    """One stream per purpose: the reading probability draws only from the nest stream, so
    in two runs that differ only in p_read each robot moves identically until it first
    reads a message (only what it reads changes its commitment). With abandonment, so that
    committed robots go back to exploring without any read: a shared stream would shift
    their homing clocks by the reads drawn for their loops."""
    from abm.behaviour import Decision
    from abm.config import default_config
    from abm.simulation import Simulation

    def trace(p_read):
        sim = Simulation(default_config().replace(p_read=p_read, t_max=2500.0, p_alpha=0.002,
                                                  record_trajectories=True), seed=3)
        homing, decide = [], sim.behaviour.decide

        def spy(r, kind, t, data):
            if kind == Decision.HOMING:
                homing.append((r, t))
            return decide(r, kind, t, data)

        sim.behaviour.decide = spy
        sim.run()
        first_read = np.full(sim.config.n_robots, np.inf)
        for m in sim.records.messages:
            first_read[m.reader] = min(first_read[m.reader], m.t)
        segs = sorted((r, tuple(np.round(row[:5], 9)))
                      for r, _, seg in sim.records.trajectory_log for row in seg)
        return first_read, homing, segs

    read_a, homing_a, segs_a = trace(0.3)
    read_b, homing_b, segs_b = trace(0.9)
    first = np.minimum(read_a, read_b)  # each robot's first read in either run
    assert np.isfinite(first).sum() > 40

    def before(rows):
        return [row for row in rows if row[1] < first[row[0]]]

    assert before(homing_a) == before(homing_b)
    assert len([t for r, t in before(homing_a) if t > 400.0]) >= 3  # homing after abandoning
    early_a = [s for s in segs_a if s[1][1] <= first[s[0]]]
    early_b = [s for s in segs_b if s[1][1] <= first[s[0]]]
    assert len(early_a) > 5000 and early_a == early_b
    # and afterwards the runs differ: the reading probability does act
    assert segs_a != segs_b
