"""Merging categories: the smallest disc enclosing two discs (hypothesis properties)."""

from __future__ import annotations

import math

from hypothesis import given, settings
from hypothesis import strategies as st

from abm.geometry import Disc, enclosing_disc

coord = st.floats(-5, 5, allow_nan=False)
radius = st.floats(0.01, 2, allow_nan=False)
discs = st.builds(Disc, coord, coord, radius)


@settings(max_examples=400, deadline=None)
@given(discs, discs)
def test_the_merged_disc_contains_both_discs(a, b):
    m = enclosing_disc(a, b)
    assert m.contains_disc(a) and m.contains_disc(b)


@settings(max_examples=400, deadline=None)
@given(discs, discs)
def test_the_merged_disc_is_the_smallest_such_disc(a, b):
    m = enclosing_disc(a, b)
    d = math.hypot(a.x - b.x, a.y - b.y)
    # lower bound: along the line of centres both far edges must be covered; and the
    # merged disc is never smaller than the larger disc
    lower = max(0.5 * (d + a.r + b.r), a.r, b.r)
    assert m.r <= lower + 1e-9
    assert m.r >= max(a.r, b.r) - 1e-12


@settings(max_examples=400, deadline=None)
@given(discs, discs)
def test_merging_is_symmetric(a, b):
    m1, m2 = enclosing_disc(a, b), enclosing_disc(b, a)
    assert math.isclose(m1.r, m2.r, rel_tol=1e-12, abs_tol=1e-12)
    assert math.hypot(m1.x - m2.x, m1.y - m2.y) < 1e-9


@settings(max_examples=400, deadline=None)
@given(discs, st.floats(0, 1), st.floats(0, 2 * math.pi), st.floats(0.01, 0.99))
def test_a_disc_inside_another_merges_into_the_larger(big, frac, angle, shrink):
    r = big.r * shrink
    offset = (big.r - r) * frac
    small = Disc(big.x + offset * math.cos(angle), big.y + offset * math.sin(angle), r)
    assert enclosing_disc(big, small) == big
    assert enclosing_disc(small, big) == big


def test_two_equal_touching_discs_merge_into_one_of_twice_the_radius():
    m = enclosing_disc(Disc(-1, 0, 1), Disc(1, 0, 1))
    assert (m.x, m.y, m.r) == (0.0, 0.0, 2.0)
