"""Neighbour queries through a uniform cell grid (docs/model.md §1.1, docs/performance.md).

Robots are bucketed into square cells by their position at one instant, and the sorted
cell keys answer two questions in a few vectorised ``searchsorted`` calls: which indexed
points may lie within a radius of some query points (``CellGrid.near``), and which pairs
of indexed points may lie within a radius of each other (``CellGrid.pairs``). Both return
a superset of the answer (everything in the cells a disc touches); callers then apply
their own exact test to the candidates, so that a query through the grid gives exactly
the robots a brute-force scan over all of them gives.

``MovingIndex`` keeps a grid of the swarm built at some instant ``t_b`` and reuses it
while ``t - t_b`` stays within a period: no robot moves faster than the fastest segment
ever planned, so a robot within ``r`` of a point at ``t`` was within
``r + speed * (t - t_b)`` of it at ``t_b``. A query costs what the neighbourhood holds,
not what the swarm holds; a rebuild costs one evaluation of every robot's position per
period.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from abm import compiled

_OFFSET = 1 << 20          # cell coordinates are clipped to [-2^20, 2^20)
_SPAN = 1 << 21            # keys: (cx + _OFFSET) * _SPAN + (cy + _OFFSET)
_MARGIN = 1e-6             # metres added to every radius against rounding


def ragged_arange(starts: np.ndarray, counts: np.ndarray) -> np.ndarray:
    """Concatenation of ``arange(s, s + c)`` for every (s, c)."""
    counts = np.asarray(counts, dtype=np.int64)
    total = int(counts.sum())
    if total == 0:
        return np.empty(0, dtype=np.int64)
    starts = np.asarray(starts, dtype=np.int64)
    offsets = np.repeat(starts - np.concatenate(([0], np.cumsum(counts)[:-1])), counts)
    return np.arange(total, dtype=np.int64) + offsets


class CellGrid:
    """Points ``(x[i], y[i])`` labelled ``ids[i]``, bucketed into cells of side ``cell``."""

    def __init__(self, x: np.ndarray, y: np.ndarray, cell: float,
                 ids: np.ndarray | None = None) -> None:
        if not cell > 0:
            raise ValueError(f"cell: expected a side > 0, got {cell!r}")
        self.cell = float(cell)
        x = np.asarray(x, dtype=float)
        y = np.asarray(y, dtype=float)
        # the _keys of the _coord's, sorted (stable: ties in point order), in one loop
        self.keys, order = compiled.cell_sort(x, y, self.cell, _OFFSET, _SPAN)
        self.ids = (np.arange(len(x)) if ids is None else np.asarray(ids))[order]

    def __len__(self) -> int:
        return len(self.keys)

    def _coord(self, v: np.ndarray) -> np.ndarray:
        c = np.floor(np.asarray(v, dtype=float) / self.cell)
        return np.clip(c, -_OFFSET, _OFFSET - 1).astype(np.int64)

    @staticmethod
    def _keys(cx: np.ndarray, cy: np.ndarray) -> np.ndarray:
        return (cx + _OFFSET) * _SPAN + (cy + _OFFSET)

    def near(self, px: np.ndarray, py: np.ndarray, radius: float) -> np.ndarray:
        """Sorted distinct labels of the points in every cell that a disc of ``radius``
        around one of the query points touches: a superset of those within ``radius``."""
        px = np.atleast_1d(np.asarray(px, dtype=float))
        py = np.atleast_1d(np.asarray(py, dtype=float))
        if len(px) == 0 or len(self.keys) == 0:
            return np.empty(0, dtype=self.ids.dtype)
        r = float(radius) + _MARGIN
        cx0, cx1 = self._coord(px - r), self._coord(px + r)
        cy0, cy1 = self._coord(py - r), self._coord(py + r)
        columns = cx1 - cx0 + 1
        point = np.repeat(np.arange(len(px)), columns)
        cx = ragged_arange(cx0, columns)
        lo = np.searchsorted(self.keys, self._keys(cx, cy0[point]), side="left")
        hi = np.searchsorted(self.keys, self._keys(cx, cy1[point]), side="right")
        found = self.ids[ragged_arange(lo, hi - lo)]
        return np.unique(found) if len(px) > 1 or len(cx) > 1 else np.sort(found)

    def near_point(self, px: float, py: float, radius: float) -> np.ndarray:
        """``near`` for one query point given as floats (the common query)."""
        return self.near_points(np.array([px]), np.array([py]), radius)

    def near_points(self, px: np.ndarray, py: np.ndarray, radius: float) -> np.ndarray:
        """``near`` in one compiled loop (every query of the engine: cheaper than the
        numpy passes at any number of points), with the scalar arithmetic of
        ``math.floor``."""
        return compiled.cells_near(self.keys, self.ids, np.asarray(px, dtype=float),
                                   np.asarray(py, dtype=float), radius + _MARGIN,
                                   self.cell, _OFFSET, _SPAN)

    def query(self, radius: float) -> tuple:
        """``(keys, ids, radius, cell, offset, span)``: a query of ``radius`` as the
        compiled kernels take it (``compiled.cells_near``'s arguments but the points)."""
        return self.keys, self.ids, radius + _MARGIN, self.cell, _OFFSET, _SPAN

    def pairs(self) -> tuple[np.ndarray, np.ndarray]:
        """Every pair of labels ``(i, j)``, ``i < j``, whose points lie in the same or in
        adjacent cells (a superset of the pairs within ``cell`` of each other), sorted by
        ``i`` then ``j``."""
        keys, ids = self.keys, self.ids
        n = len(keys)
        if n < 2:
            empty = np.empty(0, dtype=np.int64)
            return empty, empty
        own = np.arange(n)
        firsts, seconds = [], []
        # the same cell: the later points of the cell; then half of the 8 neighbours
        same_end = np.searchsorted(keys, keys, side="right")
        firsts.append(np.repeat(own, same_end - own - 1))
        seconds.append(ragged_arange(own + 1, same_end - own - 1))
        for dx, dy in ((0, 1), (1, -1), (1, 0), (1, 1)):
            target = keys + dx * _SPAN + dy
            lo = np.searchsorted(keys, target, side="left")
            hi = np.searchsorted(keys, target, side="right")
            firsts.append(np.repeat(own, hi - lo))
            seconds.append(ragged_arange(lo, hi - lo))
        a = ids[np.concatenate(firsts)]
        b = ids[np.concatenate(seconds)]
        i, j = np.minimum(a, b), np.maximum(a, b)
        order = np.lexsort((j, i))
        return i[order], j[order]


def pairs_within(x: np.ndarray, y: np.ndarray, radius: float,
                 cell: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Every pair ``(i, j)``, ``i < j``, with ``(x_i - x_j)^2 + (y_i - y_j)^2 <= radius^2``,
    sorted by ``i`` then ``j`` (the order of ``np.argwhere(np.triu(close, 1))``)."""
    grid = CellGrid(x, y, max(cell or radius, radius) + _MARGIN)
    i, j = grid.pairs()
    keep = (x[i] - x[j]) ** 2 + (y[i] - y[j]) ** 2 <= radius * radius
    return i[keep], j[keep]


def pairs_in_frames(x: np.ndarray, y: np.ndarray, frame: np.ndarray, label: np.ndarray,
                    cell: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Pairs of points of the same frame in the same or adjacent cells of side ``cell``
    (a superset of the pairs within ``cell`` of each other): labels ``(i, j)``, ``i < j``,
    and their frame. Many frames (instants) are gridded in one go."""
    if len(x) < 2:
        empty = np.empty(0, dtype=np.int64)
        return empty, empty, empty
    cx = np.clip(np.floor(x / cell), -_OFFSET + 1, _OFFSET - 2).astype(np.int64) + _OFFSET
    cy = np.clip(np.floor(y / cell), -_OFFSET + 1, _OFFSET - 2).astype(np.int64) + _OFFSET
    keys = (np.asarray(frame, dtype=np.int64) << 42) | (cx << 21) | cy
    order = np.argsort(keys, kind="stable")
    keys = keys[order]
    ids = np.asarray(label, dtype=np.int64)[order]
    n = len(keys)
    own = np.arange(n)
    firsts, seconds = [], []
    same_end = np.searchsorted(keys, keys, side="right")
    firsts.append(np.repeat(own, same_end - own - 1))
    seconds.append(ragged_arange(own + 1, same_end - own - 1))
    for dx, dy in ((0, 1), (1, -1), (1, 0), (1, 1)):
        target = keys + (dx << 21) + dy
        lo = np.searchsorted(keys, target, side="left")
        hi = np.searchsorted(keys, target, side="right")
        firsts.append(np.repeat(own, hi - lo))
        seconds.append(ragged_arange(lo, hi - lo))
    first = np.concatenate(firsts)
    a, b = ids[first], ids[np.concatenate(seconds)]
    return np.minimum(a, b), np.maximum(a, b), keys[first] >> 42


class MovingIndex:
    """A cell grid of moving robots, rebuilt from their positions at most every
    ``period`` simulated seconds (see the module's docstring)."""

    def __init__(self, positions: Callable[[float], tuple[np.ndarray, np.ndarray]],
                 cell: float, period: float) -> None:
        self._positions = positions
        self.cell = cell
        self.period = period
        self.grid: CellGrid | None = None
        self.t_built = -np.inf
        self.rebuilds = 0

    def grid_at(self, t: float, speed: float) -> tuple[CellGrid, float]:
        """The grid for a query at ``t``, and how far a robot may have moved since it was
        built."""
        if self.grid is None or not 0.0 <= t - self.t_built <= self.period:
            x, y = self._positions(t)
            self.grid = CellGrid(x, y, self.cell)
            self.t_built = t
            self.rebuilds += 1
        return self.grid, speed * (t - self.t_built) * (1.0 + 1e-9)

    def near(self, t: float, px: np.ndarray, py: np.ndarray, radius: float,
             speed: float) -> np.ndarray:
        """Sorted robots that may be within ``radius`` of one of the points at ``t``, when
        no robot moves faster than ``speed``."""
        grid, slack = self.grid_at(t, speed)
        return grid.near_points(px, py, radius + slack)  # (one compiled loop)
