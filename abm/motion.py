"""Analytic e-puck kinematics (docs/model.md §2): rotation in place and straight travel.

A robot's motion is a sequence of closed-form segments, one row each of a float array
with the columns below. A rotation keeps the position and turns the heading at
``+-omega``; a straight segment keeps the heading and moves at ``v``:

    x(t) = x0 + vx (t - t0),  y(t) = y0 + vy (t - t0),  heading(t) = h0 + w (t - t0)

Area-edge crossings are roots of the segment/circle quadratic
``|p0 + vel s - c|^2 = R^2`` in the travelled time ``s``; the engine computes the ones a
decision needs (``first_entry``), and ``split_at_crossings`` cuts a whole trajectory at
every crossing so that each recorded segment lies inside one area or outside all.
Nothing is integrated step by step.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from abm import compiled

# columns of a segment array
T0, T1, X0, Y0, H0, VX, VY, W, KIND = range(9)
N_COLUMNS = 9
ROTATE, STRAIGHT = 0, 1
KIND_NAMES = ("rotate", "straight")

NO_AREA = -1
NEST, SOURCE_A, SOURCE_B = 0, 1, 2
MAX_SOURCES = 12  # A to L: no clash with U (uncommitted) nor with the classes O, X
SOURCE_NAMES = tuple(chr(ord("A") + i) for i in range(MAX_SOURCES))  # source k is letter k
AREA_NAMES = ("nest", *SOURCE_NAMES)

# a crossing closer than this to a segment's start is the point the robot stands on
# (the previous segment ended on the edge), not a new crossing
EDGE_EPS_S = 1e-9
TWO_PI = 2.0 * math.pi


def wrap_angle(a):
    """Angle(s) into [-pi, pi)."""
    return (np.asarray(a) + math.pi) % TWO_PI - math.pi


def wrap_float(a: float) -> float:
    """``wrap_angle`` of one float, in float arithmetic (the same value: Python's and
    numpy's float remainders are the same operation)."""
    return (a + math.pi) % TWO_PI - math.pi


class Arena:
    """The nest (area 0) and the sources (areas 1..K) as discs (docs/model.md §1): by
    default source A at (-d, 0) and B at (+d, 0); option ``sources`` places any number.
    Sources can appear, move or vanish during a run (option ``source_events``): an absent
    source keeps its index (commitments and words refer to it) but is no area."""

    def __init__(self, centres, radii, present=None) -> None:
        self.centres = np.array(centres, dtype=float).reshape(-1, 2)
        self.radii = np.array(radii, dtype=float).reshape(-1)
        self.present = (np.ones(len(self.radii), bool) if present is None
                        else np.array(present, dtype=bool))
        self.version = 0  # bumped at every change of the sources
        self._discs: tuple[int, list[tuple[float, float, float]]] | None = None
        self._disc_array: tuple[int, np.ndarray] | None = None
        self._sources: tuple[int, tuple[int, ...]] | None = None

    @classmethod
    def from_config(cls, cfg) -> Arena:
        """The arena at the start of a run; sources added later by ``source_events`` have
        their slots from the start, absent until they appear."""
        sources = source_list(cfg)
        world = cfg.world  # option arena_scale (docs/model.md §1.1)
        added = [e for e in getattr(cfg, "source_events", None) or () if e["action"] == "add"]
        centres = [(0.0, 0.0), *[(x, y) for x, y, _ in sources],
                   *[(e["x"], e["y"]) for e in added]]
        radii = [world.area_radius, *[r for *_, r in sources], *[e["radius"] for e in added]]
        present = [True] * (1 + len(sources)) + [False] * len(added)
        return cls(centres, radii, present)

    @property
    def radius(self) -> float:
        """The nest's radius."""
        return float(self.radii[0])

    def discs(self) -> list[tuple[float, float, float]]:
        """Every area's ``(cx, cy, radius)`` as plain floats (the same values as
        ``centres`` and ``radii``; scalar code reads them without numpy scalars), kept
        until the sources change."""
        if self._discs is None or self._discs[0] != self.version:
            rows = np.column_stack((self.centres, self.radii)).tolist()
            self._discs = (self.version, [tuple(row) for row in rows])
        return self._discs[1]

    def disc_array(self) -> np.ndarray:
        """``discs`` as an array (compiled code reads it), kept until the sources
        change."""
        if self._disc_array is None or self._disc_array[0] != self.version:
            self._disc_array = (self.version, np.column_stack((self.centres, self.radii)))
        return self._disc_array[1]

    @property
    def n_sources(self) -> int:
        """Source slots, present or not: sources are 1..n_sources."""
        return len(self.radii) - 1

    def sources(self) -> tuple[int, ...]:
        """The sources present now (kept until the sources change)."""
        if self._sources is None or self._sources[0] != self.version:
            present = tuple(int(i) for i in np.flatnonzero(self.present[1:]) + 1)
            self._sources = (self.version, present)
        return self._sources[1]

    def area_of(self, x, y):
        """Index of the area containing each point (NO_AREA outside all)."""
        x = np.asarray(x, dtype=float)
        y = np.asarray(y, dtype=float)
        if x.ndim == 1 and x.shape == y.shape:  # (the same test in one compiled loop)
            return compiled.area_of(x, y, self.centres, self.radii, self.present, NO_AREA)
        dx = x[..., None] - self.centres[:, 0]
        dy = y[..., None] - self.centres[:, 1]
        inside = (dx * dx + dy * dy < self.radii * self.radii) & self.present
        return np.where(inside.any(axis=-1), inside.argmax(axis=-1), NO_AREA)

    def nearest_sources(self, x: float, y: float) -> list[int]:
        """The present sources whose centre is closest to (x, y) (several on exact ties)."""
        best, tied = math.inf, []
        for s in self.sources():
            d = math.hypot(x - self.centres[s, 0], y - self.centres[s, 1])
            if d < best:
                best, tied = d, [s]
            elif d == best:
                tied.append(s)
        return tied

    def nearest_source(self, x: float, y: float) -> int:
        """The present source whose centre is closest (exact ties: -1)."""
        tied = self.nearest_sources(x, y)
        return tied[0] if len(tied) == 1 else -1

    # -------------------------------------------------------------- changes (events)
    def place(self, source: int, x: float, y: float, radius: float) -> None:
        """Source ``source`` is (now) at (x, y) with ``radius``."""
        self.centres[source] = (x, y)
        self.radii[source] = radius
        self.present[source] = True
        self.version += 1

    def remove(self, source: int) -> None:
        self.present[source] = False
        self.version += 1

    def copy(self) -> Arena:
        out = Arena(self.centres.copy(), self.radii.copy(), self.present.copy())
        out.version = self.version
        return out


def source_list(cfg) -> list[tuple[float, float, float]]:
    """The sources at the start of a run, (x, y, radius) each: the option ``sources``, or
    the paper's two, A at (-d, 0) and B at (+d, 0), of radius ``area_radius`` (both scaled
    by option ``arena_scale``)."""
    sources = getattr(cfg, "sources", None)
    if sources:
        return [tuple(float(v) for v in s) for s in sources]
    world = cfg.world  # the paper's two, scaled with the swarm under arena_scale: density
    d, r = world.source_distance, world.area_radius
    return [(-d, 0.0, r), (d, 0.0, r)]


# ---------------------------------------------------------------------------------------
# evaluating segment arrays
# ---------------------------------------------------------------------------------------
def state_at(seg: np.ndarray, t: float) -> tuple[float, float, float]:
    """Position and heading at time ``t`` (clamped to the array's span)."""
    i = int(np.searchsorted(seg[:, T1], t, side="left"))
    if i >= len(seg):
        i = len(seg) - 1
        t = float(seg[i, T1])
    row = seg[i]
    dt = t - row[T0]
    return (float(row[X0] + row[VX] * dt), float(row[Y0] + row[VY] * dt),
            float(row[H0] + row[W] * dt))


def positions(seg: np.ndarray, t) -> tuple[np.ndarray, np.ndarray]:
    """Positions at many times (each within the array's span)."""
    t = np.asarray(t, dtype=float)
    i = np.minimum(np.searchsorted(seg[:, T1], t, side="left"), len(seg) - 1)
    dt = t - seg[i, T0]
    return seg[i, X0] + seg[i, VX] * dt, seg[i, Y0] + seg[i, VY] * dt


def headings(seg: np.ndarray, t) -> np.ndarray:
    t = np.asarray(t, dtype=float)
    i = np.minimum(np.searchsorted(seg[:, T1], t, side="left"), len(seg) - 1)
    return seg[i, H0] + seg[i, W] * (t - seg[i, T0])


def cut(seg: np.ndarray, t: float) -> np.ndarray:
    """The part before ``t``: later segments dropped, the last one shortened to end at t
    (``compiled.cut``; ``cut_reference`` is its numpy form)."""
    return compiled.cut(seg, t)


def cut_reference(seg: np.ndarray, t: float) -> np.ndarray:
    """``cut`` in numpy."""
    n = max(int(np.searchsorted(seg[:, T0], t, side="left")), 1)
    out = seg[:n].copy()
    if out[-1, T1] > t:
        out[-1, T1] = t
    return out


# ---------------------------------------------------------------------------------------
# random-walk draws (docs/model.md §4)
# ---------------------------------------------------------------------------------------
def wrapped_cauchy(u, rho: float):
    """Turn angles of the wrapped Cauchy law with concentration ``rho`` from uniforms ``u``
    (the C library's tangents and arctangents, on every machine: abm/compiled.py)."""
    u = np.asarray(u, dtype=float)
    return compiled.wrapped_cauchy(u.ravel(), float(rho)).reshape(u.shape)


def run_durations(rng: np.random.Generator, n: int, sigma: float, alpha: float) -> np.ndarray:
    """``|X|`` for ``n`` draws of a symmetric alpha-stable X (alpha = 2: Normal(0, sigma)).

    For alpha < 2 the Chambers-Mallows-Stuck construction is used with scale
    ``sigma / sqrt(2)``, the scale at which the stable family meets N(0, sigma) at alpha=2.
    """
    if alpha >= 2.0:
        return np.abs(rng.normal(0.0, sigma, n))
    c = sigma / math.sqrt(2.0)
    vv = rng.uniform(-math.pi / 2, math.pi / 2, n)
    ww = rng.exponential(1.0, n)
    # sin(alpha v) / cos(v) ** (1 / alpha) * (cos((1 - alpha) v) / w) ** ((1 - alpha) / alpha)
    x = compiled.stable_variates(vv, ww, float(alpha))
    return np.abs(c * x)


# ---------------------------------------------------------------------------------------
# building segment arrays
# ---------------------------------------------------------------------------------------
def walk(t: float, x: float, y: float, h: float, turns: np.ndarray, runs: np.ndarray,
         v: float, omega: float) -> np.ndarray:
    """Correlated-random-walk steps: rotate by ``turns[i]``, then go straight ``runs[i]`` s.
    The rows come from one compiled call (abm/compiled.py), the same to the bit as
    ``walk_reference``'s numpy passes."""
    return compiled.walk(t, x, y, h, turns, runs, v, omega)


def walk_reference(t: float, x: float, y: float, h: float, turns: np.ndarray,
                   runs: np.ndarray, v: float, omega: float) -> np.ndarray:
    """``walk`` in numpy passes: the reference the tests compare the compiled loop with."""
    n = len(turns)
    heading = h + np.cumsum(turns)
    cos_h, sin_h = compiled.cos_sin(heading)  # (the C library's: the engine's values)
    out = np.empty((n, 2, N_COLUMNS))  # step i: its rotation, then its straight run
    rot, run = out[:, 0], out[:, 1]
    dur = np.empty((n, 2))
    dur[:, 0] = np.abs(turns) / omega
    dur[:, 1] = runs
    ends = np.cumsum(dur.ravel())
    ends += t
    seg = out.reshape(2 * n, N_COLUMNS)
    seg[:, T1] = ends
    seg[0, T0] = t
    seg[1:, T0] = ends[:-1]
    step = v * runs
    xs = np.cumsum(step * cos_h)
    ys = np.cumsum(step * sin_h)
    out[0, :, X0] = x
    out[1:, :, X0] = (x + xs[:-1])[:, None]
    out[0, :, Y0] = y
    out[1:, :, Y0] = (y + ys[:-1])[:, None]
    rot[:, H0] = heading - turns
    run[:, H0] = heading
    rot[:, VX:W] = 0.0
    run[:, VX] = v * cos_h
    run[:, VY] = v * sin_h
    rot[:, W] = np.sign(turns) * omega
    run[:, W] = 0.0
    rot[:, KIND] = ROTATE
    run[:, KIND] = STRAIGHT
    return seg


def turn_run(t: float, x: float, y: float, h: float, turn: float, duration: float,
             v: float, omega: float) -> np.ndarray:
    """Rotate in place by ``turn`` rad, then go straight for ``duration`` s."""
    rows: list[tuple] = []
    _append_turn_run(rows, t, x, y, h, turn, duration, v, omega)
    return np.array(rows)


def _append_turn_run(rows: list[tuple], t, x, y, h, turn, duration, v, omega) -> float:
    """Append ``turn_run``'s two rows (tuples of plain floats) to ``rows``; their end."""
    t1 = t + abs(turn) / omega
    nh = h + turn
    t2 = t1 + duration
    rows.append((t, t1, x, y, h, 0.0, 0.0, math.copysign(omega, turn) if turn else 0.0,
                 ROTATE))
    rows.append((t1, t2, x, y, nh, v * math.cos(nh), v * math.sin(nh), 0.0, STRAIGHT))
    return t2


def hold(t: float, x: float, y: float, h: float) -> np.ndarray:
    """Stand still at (x, y) from ``t`` on, for ever (a rotation of zero angle)."""
    return np.array([(t, math.inf, x, y, h, 0.0, 0.0, 0.0, ROTATE)])


def go_via(t: float, x: float, y: float, h: float, points: list[tuple[float, float]],
           v: float, omega: float, pauses: list[float] | None = None) -> np.ndarray:
    """For each waypoint in turn: rotate in place (shortest way) to face it, go straight to
    it, then stay there ``pauses[i]`` s if given (a pause is a rotation of zero angle; a
    zero pause adds no row)."""
    return np.array(go_via_rows(t, x, y, h, points, v, omega, pauses))


def go_via_rows(t: float, x: float, y: float, h: float, points: list[tuple[float, float]],
                v: float, omega: float, pauses: list[float] | None = None) -> list[tuple]:
    """``go_via`` as a list of row tuples of plain floats (scalar code reads them without
    indexing numpy rows): ``turn_run``'s rows for each waypoint, then its pause."""
    rows: list[tuple] = []
    for i, (tx, ty) in enumerate(points):
        dist = math.hypot(tx - x, ty - y)
        target_h = math.atan2(ty - y, tx - x) if dist > 0 else h
        turn = wrap_float(target_h - h)
        t = _append_turn_run(rows, t, x, y, h, turn, dist / v, v, omega)
        x, y, h = tx, ty, h + turn
        if pauses is not None and pauses[i] > 0.0:
            rows.append((t, t + pauses[i], x, y, h, 0.0, 0.0, 0.0, ROTATE))
            t += pauses[i]
    return rows


def go_to(t: float, x: float, y: float, h: float, tx: float, ty: float,
          v: float, omega: float) -> np.ndarray:
    """Rotate in place (shortest way) to face ``(tx, ty)``, then go straight to it."""
    return go_via(t, x, y, h, [(tx, ty)], v, omega)


# ---------------------------------------------------------------------------------------
# area crossings
# ---------------------------------------------------------------------------------------
def segment_entry(row: np.ndarray | list[float], cx: float, cy: float, radius: float,
                  after: float = -math.inf) -> float:
    """Instant a straight segment enters the disc ``(cx, cy, radius)`` (inf: never)."""
    vx, vy = row[VX], row[VY]
    a = vx * vx + vy * vy
    if a == 0.0:
        return math.inf
    dx, dy = row[X0] - cx, row[Y0] - cy
    b = dx * vx + dy * vy
    c = dx * dx + dy * dy - radius * radius
    disc = b * b - a * c
    if disc <= 0.0 or b >= 0.0:  # misses the circle, or moving away from its centre
        return math.inf
    s = (-b - math.sqrt(disc)) / a
    t = row[T0] + s
    if s <= EDGE_EPS_S or t > row[T1] or t <= after:
        return math.inf
    return float(t)


_AREAS: dict[tuple[int, ...], np.ndarray] = {}  # areas tuples as arrays, for the loop


def first_entry(seg: np.ndarray, arena: Arena, areas: tuple[int, ...], after: float,
                before: float = math.inf) -> tuple[float, int, float, float] | None:
    """First entry into one of ``areas`` in (after, before]: (t, area, x, y), on a contiguous
    segment array (each row starts where the previous one ends, as plans do). A compiled
    loop (abm/compiled.py), the same to the bit as ``first_entry_reference``."""
    if not areas:
        return None
    areas = tuple(areas)
    rows = _AREAS.get(areas)
    if rows is None:
        rows = _AREAS[areas] = np.array(areas, dtype=np.int64)
    found, t, k, x, y = compiled.first_entry_rows(seg, arena.centres, arena.radii, rows,
                                                  after, before, EDGE_EPS_S)
    return (t, areas[k], x, y) if found else None


def first_entry_reference(seg: np.ndarray, arena: Arena, areas: tuple[int, ...],
                          after: float, before: float = math.inf
                          ) -> tuple[float, int, float, float] | None:
    """``first_entry`` in numpy passes: the reference of the compiled loop."""
    # a path whose segments' starts and ends keep out of an area's bounding square (with a
    # margin) never enters it: a cheap exact test that most walks pass
    xs, ys = seg[:, X0], seg[:, Y0]
    x_lo, x_hi, y_lo, y_hi = float(xs.min()), float(xs.max()), float(ys.min()), float(ys.max())
    t0, t1, x0, y0, _, vx0, vy0 = seg[-1, :VY + 1].tolist()
    dt = t1 - t0
    xe, ye = x0 + vx0 * dt, y0 + vy0 * dt
    x_lo, x_hi, y_lo, y_hi = min(x_lo, xe), max(x_hi, xe), min(y_lo, ye), max(y_hi, ye)
    discs = arena.discs()
    for a in areas:  # each area's own radius (sources may be larger than the nest)
        cxa, cya, ra = discs[a]
        reach = ra + 1e-6
        if not (x_hi < cxa - reach or x_lo > cxa + reach
                or y_hi < cya - reach or y_lo > cya + reach):
            break
    else:
        return None
    rows = seg[(seg[:, KIND] == STRAIGHT) & (seg[:, T1] > after) & (seg[:, T0] < before)]
    if len(rows) == 0 or not areas:
        return None
    idx = list(areas)
    cx = arena.centres[idx, 0]
    cy = arena.centres[idx, 1]
    r2 = arena.radii[idx] ** 2
    vx = rows[:, VX, None]
    vy = rows[:, VY, None]
    dx = rows[:, X0, None] - cx
    dy = rows[:, Y0, None] - cy
    b = dx * vx + dy * vy
    a = vx * vx + vy * vy
    disc = b * b - a * (dx * dx + dy * dy - r2)
    cand = (disc > 0.0) & (b < 0.0)
    if not cand.any():
        return None
    with np.errstate(invalid="ignore"):
        s = (-b - np.sqrt(np.where(cand, disc, 0.0))) / a
    t = rows[:, T0, None] + s
    ok = cand & (s > EDGE_EPS_S) & (t <= rows[:, T1, None]) & (t > after)
    if not ok.any():
        return None
    t = np.where(ok, t, np.inf)
    i, j = np.unravel_index(int(np.argmin(t)), t.shape)
    si = s[i, j]
    x = float(rows[i, X0] + vx[i, 0] * si)
    return float(t[i, j]), idx[j], x, float(rows[i, Y0] + vy[i, 0] * si)


def cut_at(seg: np.ndarray, times: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Split every segment that spans one of ``times`` there: the new array and, for each
    of its rows, the row of ``seg`` it comes from (in order)."""
    times = np.sort(np.asarray(times, dtype=float))
    inside = (times[None, :] > seg[:, T0, None]) & (times[None, :] < seg[:, T1, None])
    rows, which = np.nonzero(inside)
    n = len(seg)
    parent = np.concatenate((np.arange(n), rows))
    offset = np.concatenate((np.zeros(n), times[which] - seg[rows, T0]))
    order = np.lexsort((offset, parent))
    parent, offset = parent[order], offset[order]
    out = seg[parent].copy()
    out[:, T0] += offset
    out[:, X0] += out[:, VX] * offset
    out[:, Y0] += out[:, VY] * offset
    out[:, H0] += out[:, W] * offset
    same_next = np.zeros(len(parent), bool)
    same_next[:-1] = parent[1:] == parent[:-1]
    out[same_next, T1] = out[np.flatnonzero(same_next) + 1, T0]
    return out, parent


@dataclass(frozen=True)
class Crossings:
    """Every edge crossing of a trajectory, in time order."""

    t: np.ndarray
    area: np.ndarray
    entering: np.ndarray
    x: np.ndarray
    y: np.ndarray
    segment: np.ndarray  # row of the unsplit array the crossing lies on

    def __len__(self) -> int:
        return len(self.t)


def split_at_crossings(seg: np.ndarray, arena: Arena) -> tuple[np.ndarray, np.ndarray, Crossings]:
    """Cut every straight segment at each area-edge crossing.

    Returns the split array, the area each piece lies in, and the crossings. Works on any
    concatenation of segment arrays (rows need not be one robot's or in time order).
    """
    straight = np.flatnonzero(seg[:, KIND] == STRAIGHT)
    r2 = np.where(arena.present, arena.radii * arena.radii, -1.0)  # absent: never crossed
    vx = seg[straight, VX, None]
    vy = seg[straight, VY, None]
    dx = seg[straight, X0, None] - arena.centres[:, 0]
    dy = seg[straight, Y0, None] - arena.centres[:, 1]
    a = vx * vx + vy * vy
    b = dx * vx + dy * vy
    disc = b * b - a * (dx * dx + dy * dy - r2)
    dur = (seg[straight, T1] - seg[straight, T0])[:, None]
    with np.errstate(invalid="ignore", divide="ignore"):
        root = np.sqrt(np.where(disc > 0, disc, np.nan))
        s_in = (-b - root) / a
        s_out = (-b + root) / a
    # a crossing at either end of a segment is where it starts or stops, not a cut
    hit_in = (s_in > EDGE_EPS_S) & (s_in < dur - EDGE_EPS_S)
    hit_out = (s_out > EDGE_EPS_S) & (s_out < dur - EDGE_EPS_S)
    rows_in, areas_in = np.nonzero(hit_in)
    rows_out, areas_out = np.nonzero(hit_out)
    parent = np.concatenate((straight[rows_in], straight[rows_out]))
    offset = np.concatenate((s_in[rows_in, areas_in], s_out[rows_out, areas_out]))
    area = np.concatenate((areas_in, areas_out))
    entering = np.concatenate((np.ones(len(rows_in), bool), np.zeros(len(rows_out), bool)))
    order = np.lexsort((offset, parent))
    parent, offset, area, entering = parent[order], offset[order], area[order], entering[order]
    crossings = Crossings(
        seg[parent, T0] + offset, area, entering,
        seg[parent, X0] + seg[parent, VX] * offset,
        seg[parent, Y0] + seg[parent, VY] * offset, parent,
    )
    # the original rows plus one new piece starting at each crossing
    n = len(seg)
    all_parent = np.concatenate((np.arange(n), parent))
    all_offset = np.concatenate((np.zeros(n), offset))
    order = np.lexsort((all_offset, all_parent))
    p, off = all_parent[order], all_offset[order]
    out = seg[p].copy()
    out[:, T0] += off
    out[:, X0] += out[:, VX] * off
    out[:, Y0] += out[:, VY] * off
    out[:, H0] += out[:, W] * off
    same_parent_next = np.zeros(len(p), bool)
    same_parent_next[:-1] = p[1:] == p[:-1]
    out[same_parent_next, T1] = out[np.flatnonzero(same_parent_next) + 1, T0]
    mid = 0.5 * (out[:, T1] - out[:, T0])
    areas = arena.area_of(out[:, X0] + out[:, VX] * mid, out[:, Y0] + out[:, VY] * mid)
    return out, areas, crossings
