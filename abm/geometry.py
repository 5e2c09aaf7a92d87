"""Plane geometry of the category game (docs/model.md §9): discs and their merging."""

from __future__ import annotations

import math
from typing import NamedTuple

_EPS = 1e-12


class Disc(NamedTuple):
    x: float
    y: float
    r: float

    def contains_point(self, x: float, y: float, eps: float = 1e-12) -> bool:
        return (x - self.x) ** 2 + (y - self.y) ** 2 <= (self.r + eps) ** 2

    def contains_disc(self, other: Disc, eps: float = 1e-9) -> bool:
        return math.hypot(other.x - self.x, other.y - self.y) + other.r <= self.r + eps


def enclosing_disc(a: Disc, b: Disc) -> Disc:
    """The smallest disc containing both discs.

    If one contains the other it is the larger one; otherwise its diameter is the segment
    through both centres from the far edge of one disc to the far edge of the other, of
    length ``|c_a - c_b| + r_a + r_b`` (no disc containing both can be narrower along
    that line).
    """
    d = math.hypot(b.x - a.x, b.y - a.y)
    if d + b.r <= a.r + _EPS:  # (tolerance: an internally tangent disc is inside)
        return a
    if d + a.r <= b.r + _EPS:
        return b
    r = 0.5 * (d + a.r + b.r)
    k = (r - a.r) / d
    return Disc(a.x + (b.x - a.x) * k, a.y + (b.y - a.y) * k, r)
