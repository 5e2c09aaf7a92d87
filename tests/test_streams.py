"""Random streams (docs/model.md §2, §11): geometric waiting times and stream independence."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import stats

from abm.context import StepClock
from abm.streams import Streams, Uniforms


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
    assert np.array_equal(d.decision[0].rng.random(3), e.decision[0].rng.random(3))
