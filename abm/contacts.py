"""Proximity edges: the exact intervals during which two robots are within ``d_comm``.

Found from the executed segments, never by sampling. Between consecutive breakpoints of
two robots' trajectories both move linearly, so their squared distance is a quadratic in
time and the in-range part of each piece is the interval between its two roots.

To avoid solving every pair on every piece, a coarse pass first evaluates pairwise
distances on a grid of step ``window``: a robot moves at most ``v`` per second, so within
a window the distance of a pair is at least ``(d_k + d_k+1) / 2 - v * window`` (``d_k``,
``d_k+1`` the distances at the window's ends). A pair the bound allows is within
``d + v * window`` at one of the window's ends, so only the pairs that a cell grid of that
side puts near each other at a grid instant are evaluated (abm/spatial.py): the pass costs
what the neighbourhoods hold, not N^2. Only the (pair, window) candidates that bound
allows are solved exactly: a run of consecutive candidate windows of a pair is one
span, cut only at the robots' own segment breakpoints, the spans taken in time order (a
stretch of time at a time), so that the segments they read are in the caches. The spans are
solved in one compiled loop (abm/compiled.py; ``_exact`` is its numpy reference, the same
to the bit), and the in-range pieces joined into maximal contacts.
"""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np
import pyarrow as pa

from abm.compiled import MERGE_EPS as _MERGE_EPS
from abm.compiled import (
    candidate_codes,
    code_runs,
    exact_spans,
    join_runs,
    last_states,
    track_points,
)
from abm.context import CommitmentEvent
from abm.motion import T0, T1, VX, VY, X0, Y0
from abm.spatial import pairs_in_frames
from abm.swarm import STATE_NAMES


def robot_tracks(log: list[tuple[int, int, np.ndarray]], n_robots: int) -> list[np.ndarray]:
    """Each robot's executed segments, in time order, zero-length ones dropped."""
    parts: list[list[np.ndarray]] = [[] for _ in range(n_robots)]
    for robot, _, seg in log:
        parts[robot].append(seg)
    tracks = []
    for robot_parts in parts:
        seg = np.concatenate(robot_parts)
        seg = seg[seg[:, T1] > seg[:, T0]]
        tracks.append(seg[np.argsort(seg[:, T0], kind="stable")])
    return tracks


class _Tracks:
    """All robots' segments as contiguous columns, with each robot's block offset in time
    so that one ``searchsorted`` finds the segment of any (robot, time) query."""

    def __init__(self, tracks: list[np.ndarray], t_end: float) -> None:
        self.offset = 2.0 * t_end + 10.0
        seg = np.concatenate(tracks)
        self.t0, self.t1 = seg[:, T0].copy(), seg[:, T1].copy()
        self.x0, self.y0 = seg[:, X0].copy(), seg[:, Y0].copy()
        self.vx, self.vy = seg[:, VX].copy(), seg[:, VY].copy()
        # the same columns side by side (t0, x0, y0, vx, vy): one gather fetches a segment
        self.segs = np.stack((self.t0, self.x0, self.y0, self.vx, self.vy), axis=1)
        lengths = [len(s) for s in tracks]
        self.start = np.concatenate(([0], np.cumsum(lengths)))
        self.key_t1 = self.t1 + np.repeat(np.arange(len(tracks)), lengths) * self.offset
        self.n = len(tracks)

    def index(self, robots: np.ndarray, t: np.ndarray,
              guess: np.ndarray | None = None) -> np.ndarray:
        """Row of the segment each robot is on at time ``t`` (clamped to its track).
        ``guess``: a likely row for each query; it is checked, and the answer is the same
        as without it (searched where the guess is wrong)."""
        key = t + robots * self.offset
        if guess is None:
            i = np.searchsorted(self.key_t1, key, side="left")
        else:
            # the search's answer is the row whose key is the first at or after the query's
            before = self.key_t1[np.maximum(guess - 1, 0)]
            right = (self.key_t1[guess] >= key) & ((guess == 0) | (before < key))
            i = guess.copy()
            wrong = np.flatnonzero(~right)
            i[wrong] = np.searchsorted(self.key_t1, key[wrong], side="left")
        return np.minimum(i, self.start[robots + 1] - 1)

    def grid_index(self, grid: np.ndarray) -> np.ndarray:
        """(robot, k) -> row of the segment the robot is on at ``grid[k]``."""
        robots = np.repeat(np.arange(self.n), len(grid))
        return self.index(robots, np.tile(grid, self.n)).reshape(self.n, len(grid))

    def points(self, robots: np.ndarray, t: np.ndarray,
               guess: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``positions(robots, t, index(robots, t, guess))`` from one compiled loop
        (``abm.compiled.track_points``), the same to the bit."""
        return track_points(self.key_t1, self.start, self.t0, self.t1, self.x0, self.y0,
                            self.vx, self.vy, self.offset, robots, t, guess)

    def positions(self, robots: np.ndarray, t: np.ndarray,
                  rows: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        i = self.index(robots, t) if rows is None else rows
        dt = np.minimum(t - self.t0[i], self.t1[i] - self.t0[i])
        return self.x0[i] + self.vx[i] * dt, self.y0[i] + self.vy[i] * dt


def _ragged_arange(starts: np.ndarray, counts: np.ndarray) -> np.ndarray:
    """Concatenation of ``arange(s, s + c)`` for every (s, c)."""
    total = int(counts.sum())
    if total == 0:
        return np.empty(0, dtype=np.int64)
    offsets = np.repeat(starts - np.concatenate(([0], np.cumsum(counts)[:-1])), counts)
    return np.arange(total) + offsets


def contact_intervals(tracks: list[np.ndarray] | _Tracks, t_end: float, d: float, v: float,
                      window: float = 2.0) -> tuple[np.ndarray, ...]:
    """Maximal intervals with two robots within ``d``: arrays (i, j, t_start, t_end), i < j.

    Two spans of a pair are apart by a window without contact, so every contact lies
    within one span."""
    data = tracks if isinstance(tracks, _Tracks) else _Tracks(tracks, t_end)
    return _contacts(data, t_end, d, v, window)[:4]


def _contacts(data: _Tracks, t_end: float, d: float, v: float,
              window: float = 2.0) -> tuple[np.ndarray, ...]:
    """``contact_intervals``, with each contact's segments of i and j at its start (the
    rows of the piece it starts on)."""
    empty = tuple(np.empty(0) for _ in range(4)) + tuple(np.empty(0, np.int64)
                                                         for _ in range(2))
    n = data.n
    if n < 2 or t_end <= 0:
        return empty
    grid = np.append(np.arange(0.0, t_end, window), t_end)
    rows = data.grid_index(grid)
    # consecutive candidate windows of a pair form one span, solved in one go: its pieces
    # change only at the two robots' own breakpoints
    pair, w0, w1 = _spans(data, grid, rows, d + v * window)
    if len(pair) == 0:
        return empty
    pair_i, pair_j = np.divmod(pair, n)
    starts, ends, span, seg_i, seg_j = exact_spans(data.segs, rows.ravel(), rows.shape[1],
                                                   grid, pair_i, pair_j, w0, w1, d)
    return pair_i[span], pair_j[span], starts, ends, seg_i, seg_j


def _candidates(data: _Tracks, grid: np.ndarray, rows: np.ndarray, reach: float,
                points: int = 8192) -> np.ndarray:
    """Sorted codes ``(i * n + j) * n_windows + window`` (i < j) of the (pair, window)
    couples whose distance bound allows a contact within the window (see
    ``_candidate_chunks``)."""
    chunks = [code for _, code in _candidate_chunks(data, grid, rows, reach, points)]
    if not chunks:
        return np.empty(0, dtype=np.int64)
    out = np.concatenate(chunks)
    out.sort()
    return out


_PACKED_MAX = np.iinfo(np.int64).max  # the largest key with its length packed in

def _spans(data: _Tracks, grid: np.ndarray, rows: np.ndarray, reach: float,
           points: int = 8192, compiled: bool = True
           ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The maximal runs of consecutive candidate windows of a pair (``_candidates``):
    pair code ``i * n + j``, first window, window past the last.

    Found chunk by chunk of ``_candidate_chunks`` (each chunk's codes sorted while they
    are few): no run-long array of candidates is made. ``compiled``: the codes and their
    runs from ``abm.compiled`` (``candidate_codes``, ``code_runs``), each chunk's runs
    joined to those left open by the chunks before (``join_runs``), in the order they
    close: by time, a chunk at a time, then by pair, so that the exact solve meets the
    robots' segments of one stretch of time together (a third faster than in pair order,
    the robots' tracks being far larger than the caches). Otherwise the numpy reference:
    the chunks' runs sorted by pair and joined, in (pair, time) order."""
    n_windows = len(grid) - 1
    if compiled:
        empty = np.empty(0, dtype=np.int64)
        open_runs = (empty, empty, empty)
        closed = []
        for k1, code in _candidate_chunks(data, grid, rows, reach, points, True):
            code.sort()
            # a window before k1 - 1 is in this chunk or one before: runs ending before
            # it are final
            *done, p, a, b = join_runs(*open_runs, *code_runs(code, n_windows), k1 - 1)
            closed.append(done)
            open_runs = (p, a, b)
        closed.append(open_runs)
        return tuple(np.concatenate([c[k] for c in closed]) for k in range(3))
    firsts, lengths = [], []
    for _, code in _candidate_chunks(data, grid, rows, reach, points, False):
        code.sort()
        first, last = _runs(code, 1, n_windows)
        firsts.append(code[first])
        lengths.append(last - first + 1)
    if not firsts:
        empty = np.empty(0, dtype=np.int64)
        return empty, empty, empty
    key, length = np.concatenate(firsts), np.concatenate(lengths)
    # in key order (a window is a candidate once: the keys are distinct); sorting keys
    # that carry the length too is faster than an argsort, where they fit in 63 bits
    if int(key.max()) < _PACKED_MAX // (n_windows + 1) - 1:
        key *= n_windows + 1
        key += length
        key.sort()
        key, length = np.divmod(key, n_windows + 1)
    else:
        order = np.argsort(key)
        key, length = key[order], length[order]
    first, last = _runs(key, length, n_windows)
    pair, w0 = np.divmod(key[first], n_windows)
    w1 = key[last] + length[last] - pair * n_windows
    return pair, w0, w1


def _runs(code: np.ndarray, length: np.ndarray | int,
          n_windows: int) -> tuple[np.ndarray, np.ndarray]:
    """First and last index of every run of sorted codes of one pair where each starts
    where the one before ends (a code covers ``length`` windows from its own)."""
    new = np.empty(len(code), bool)
    new[:1] = True
    np.not_equal(np.diff(code), length[:-1] if np.ndim(length) else length, out=new[1:])
    new |= code % n_windows == 0  # (the next pair's first window)
    first = np.flatnonzero(new)
    return first, np.append(first[1:] - 1, len(code) - 1)


def _candidate_chunks(data: _Tracks, grid: np.ndarray, rows: np.ndarray,
                      reach: float, points: int, compiled: bool = False
                      ) -> Iterator[tuple[int, np.ndarray]]:
    """The codes of ``_candidates``, unsorted, chunk by chunk of grid instants (some
    ``points`` positions each), with the instant past each chunk's (``k1``; the chunk's
    windows start at ``k0 - 1 .. k1 - 1``); a window is in one chunk only.

    A candidate needs its window's two end distances to sum to at most ``2 reach``, so
    the pair is within ``reach`` at the nearer end. Only the pairs a cell grid of side
    ``reach`` puts in the same or adjacent cells at a grid instant are tested, for the
    window starting there and the one ending there; a window is kept from its nearer end
    only (its start on a tie), so once. The cost grows with the pairs near each other,
    not with N^2. The test itself is the single-precision one of the all-pairs pass it
    replaces (the same candidates, to the bit). ``compiled``: the same codes, in another
    order, from ``abm.compiled.candidate_codes`` (its own cell grid, one loop, no
    temporaries); this numpy form is its reference."""
    n = data.n
    n_windows = len(grid) - 1
    limit = np.float32((2.0 * reach + 1e-6) ** 2)
    # the nearer end of a candidate is within reach, up to float32 rounding (~1e-6 m)
    near = np.float32((reach + 1e-5) ** 2)
    bound = np.float32(2.0 * reach + 1e-6)  # (a float32 sum is compared in float32)
    cell = reach + 1e-3  # float32 positions are within 1e-4 m of the float64 ones
    chunk = max(points // n, 1)  # grid instants at a time
    for k0 in range(0, n_windows + 1, chunk):
        k1 = min(k0 + chunk, n_windows + 1)  # grid instants k0 .. k1 - 1 are searched
        frames = k1 - k0
        # float32 positions at instants k0 - 1 .. k1 (NaN past the grid: never near)
        cols = frames + 2
        c0, c1 = max(k0 - 1, 0), min(k1 + 1, n_windows + 1)
        times = np.broadcast_to(grid[c0:c1], (n, c1 - c0))
        robots = np.broadcast_to(np.arange(n)[:, None], times.shape)
        x64, y64 = data.positions(robots.ravel(), times.ravel(), rows[:, c0:c1].ravel())
        x64 = x64.reshape(n, c1 - c0)
        y64 = y64.reshape(n, c1 - c0)
        x = np.full((n, cols), np.nan, np.float32)
        y = np.full((n, cols), np.nan, np.float32)
        first = c0 - (k0 - 1)  # column of instant c0
        x[:, first:first + c1 - c0] = x64
        y[:, first:first + c1 - c0] = y64
        mid = slice(1 - first, 1 - first + frames)  # instants k0 .. k1 - 1 in x64
        if compiled:  # the same tests in one compiled loop (abm/compiled.py)
            yield k1, candidate_codes(x, y, x64[:, mid], y64[:, mid], k0, n_windows, cell,
                                      near, limit, bound)
            continue
        x, y = x.ravel(), y.ravel()
        frame = np.broadcast_to(np.arange(frames), (n, frames)).ravel()
        # labelled by their flat place in x, y (which orders them by robot in a frame)
        label = (np.arange(n)[:, None] * cols + np.arange(1, frames + 1)).ravel()
        fi, fj, _ = pairs_in_frames(x64[:, mid].ravel(), y64[:, mid].ravel(), frame, label,
                                    cell)
        if len(fi) == 0:
            yield k1, np.empty(0, dtype=np.int64)
            continue
        codes = []
        dx = x[fj] - x[fi]
        dy = y[fj] - y[fi]
        sq = dx * dx + dy * dy
        # integer selections throughout: a boolean mask is several times slower to apply
        keep = np.flatnonzero(sq <= near)
        fi, fj, sq = fi[keep], fj[keep], sq[keep]
        for step in (1, -1):  # the window starting at the instant, then the one ending there
            dx = x[fj + step] - x[fi + step]
            dy = y[fj + step] - y[fi + step]
            other = dx * dx + dy * dy
            sq0, sq1 = (sq, other) if step == 1 else (other, sq)
            ok = (sq0 <= limit) & (sq1 <= limit)
            ok &= np.sqrt(sq0) + np.sqrt(sq1) <= bound
            ok &= (sq <= other) if step == 1 else (sq < other)
            ok = np.flatnonzero(ok)
            ri, ci = np.divmod(fi[ok], cols)
            # the window's start: instant k0 + ci - 1, less one when it ends there
            start = ci + (k0 - 1 if step == 1 else k0 - 2)
            codes.append((ri * n + fj[ok] // cols) * n_windows + start)
        yield k1, np.concatenate(codes)


def _exact(data: _Tracks, grid: np.ndarray, rows: np.ndarray, ci: np.ndarray, cj: np.ndarray,
           w0: np.ndarray, w1: np.ndarray, d: float,
           block: int = 1 << 14) -> tuple[np.ndarray, ...]:
    """Maximal in-range intervals within every candidate span ``[grid[w0], grid[w1]]`` of a
    pair: starts, ends, span index, segments of i and j at the start; those of the spans
    solved as one piece first, then those of the spans cut into pieces, each in span
    order.

    The spans are solved ``block`` at a time, so that the temporaries stay small (in
    cache, not freshly mapped memory); the result is the same as in one go. Runs use the
    compiled ``abm.compiled.exact_spans``, the same to the bit and about twice as fast
    (its breakpoint merge and roots are one loop, not many numpy passes); this numpy form
    is the reference the tests compare it with."""
    whole: list[tuple[np.ndarray, ...]] = []
    parts: list[tuple[np.ndarray, ...]] = []
    n_cut = 0  # spans cut into pieces so far
    flat, width = rows.ravel(), rows.shape[1]  # (a flat gather is faster than rows[i, k])
    for a in range(0, len(ci), block):
        span = np.arange(a, min(a + block, len(ci)))
        bi, bj, b0, b1 = ci[span] * width, cj[span] * width, w0[span], w1[span]
        lo, hi = grid[b0], grid[b1]
        # the segments of each robot over its candidate's span are first .. last
        first_i, first_j = flat[bi + b0], flat[bj + b0]
        inner_i = flat[bi + b1] - first_i
        inner_j = flat[bj + b1] - first_j
        # spans on which neither robot changes segment are one piece each; the others are
        # cut at every breakpoint of either robot
        simple = (inner_i == 0) & (inner_j == 0)
        one = np.flatnonzero(simple)
        whole.append(_in_range(data, span[one], lo[one], hi[one], first_i[one], first_j[one],
                               d))
        many = np.flatnonzero(~simple)
        if len(many) == 0:
            continue
        owner, p0, p1, si, sj = _pieces(data, lo[many], hi[many], first_i[many],
                                        first_j[many], inner_i[many], inner_j[many], n_cut)
        n_cut += len(many)
        parts.append(_join(*_in_range(data, span[many[owner]], p0, p1, si, sj, d)))
    if not whole:
        return tuple(np.empty(0) for _ in range(2)) + tuple(np.empty(0, np.int64)
                                                            for _ in range(3))
    return tuple(np.concatenate([p[k] for p in whole] + [p[k] for p in parts])
                 for k in range(5))


def _pieces(data: _Tracks, lo, hi, first_i, first_j, inner_i, inner_j, base: int = 0):
    """Cut each span at both robots' segment breakpoints: (span, start, end, segment of i,
    segment of j) of every piece, in span order then time. ``base``: the number of the
    first span among all those cut, which the sort key holds (so that a block of spans is
    cut exactly as it is among all)."""
    n_cand = len(lo)
    if n_cand == 0:
        empty = np.empty(0, dtype=np.int64)
        return empty, np.empty(0), np.empty(0), empty, empty
    # breakpoints: the span's start (label 0) and the starts of the robots' later segments
    # (label 1 for robot i, 2 for robot j)
    own = np.arange(n_cand)
    owner = np.concatenate((own, np.repeat(own, inner_i), np.repeat(own, inner_j)))
    label = np.concatenate((np.zeros(n_cand, np.int8), np.ones(int(inner_i.sum()), np.int8),
                            np.full(int(inner_j.sum()), 2, np.int8)))
    times = np.concatenate((lo, data.t0[_ragged_arange(first_i + 1, inner_i)],
                            data.t0[_ragged_arange(first_j + 1, inner_j)]))
    frac = np.clip((times - lo[owner]) / (hi - lo)[owner], 0.0, 1.0)
    order = np.argsort((owner + base) + frac * 0.999, kind="stable")
    owner, label = owner[order], label[order]
    times = np.maximum(times[order], lo[owner])
    # a piece runs from a breakpoint to the next one of its span (or the span's end); the
    # span's start sorts first (smallest key, first given)
    starts = np.flatnonzero(np.diff(owner, prepend=-1))
    nxt = np.empty_like(times)
    nxt[:-1] = times[1:]
    nxt[starts[1:] - 1] = hi[:-1]
    nxt[-1] = hi[-1]
    # each robot's segment on a piece: its first one, plus its breakpoints passed so far
    seen_i = np.cumsum(label == 1)
    seen_j = np.cumsum(label == 2)
    at_head = starts[owner]
    si = first_i[owner] + (seen_i - seen_i[at_head])
    sj = first_j[owner] + (seen_j - seen_j[at_head])
    keep = np.flatnonzero(nxt > times)
    return owner[keep], times[keep], nxt[keep], si[keep], sj[keep]


def _in_range(data: _Tracks, owner, p0, p1, si, sj, d: float):
    """The sub-interval of each piece [p0, p1] with the two robots within ``d``, where there
    is one: the relative motion dp + dv s is linear, so |dp + dv s| <= d between two roots.
    Returns starts, ends, owners and segments of the pieces that have one."""
    t0i, x0i, y0i, vxi, vyi = np.take(data.segs, si, axis=0).T
    t0j, x0j, y0j, vxj, vyj = np.take(data.segs, sj, axis=0).T
    dti, dtj = p0 - t0i, p0 - t0j
    px = (x0i - x0j) + (vxi * dti - vxj * dtj)
    py = (y0i - y0j) + (vyi * dti - vyj * dtj)
    dvx = vxi - vxj
    dvy = vyi - vyj
    a = dvx * dvx + dvy * dvy
    b = px * dvx + py * dvy
    c = px * px + py * py - d * d
    disc = b * b - a * c
    # a piece can hit only if the relative motion's line passes within d (moving) or the
    # pair is within d (not moving): the roots are found on those alone
    moving = a > 0
    may = np.flatnonzero(np.where(moving, disc > 0, c < 0))
    a, b, c, disc, moving = a[may], b[may], c[may], disc[may], moving[may]
    p0, length = p0[may], p1[may] - p0[may]
    with np.errstate(invalid="ignore", divide="ignore"):
        root = np.sqrt(np.maximum(disc, 0.0))
        s1 = np.where(moving, (-b - root) / a, np.where(c < 0, 0.0, np.inf))
        s2 = np.where(moving, (-b + root) / a, np.where(c < 0, length, -np.inf))
    s1 = np.maximum(s1, 0.0)
    s2 = np.minimum(s2, length)
    hit = np.flatnonzero(s2 > s1)
    p0 = p0[hit]
    piece = may[hit]
    return p0 + s1[hit], p0 + s2[hit], owner[piece], si[piece], sj[piece]


def _join(starts: np.ndarray, ends: np.ndarray, group: np.ndarray,
          *columns: np.ndarray) -> tuple[np.ndarray, ...]:
    """Join touching sub-intervals of a group (given in group, then time order): starts,
    ends, group and ``columns`` of each joined one (those of its first part)."""
    if len(group) == 0:
        return starts, ends, group, *columns
    gap = np.ones(len(group), bool)
    gap[1:] = (group[1:] != group[:-1]) | (starts[1:] > ends[:-1] + _MERGE_EPS)
    first = np.flatnonzero(gap)
    return (starts[first], np.maximum.reduceat(ends, first), group[first],
            *(c[first] for c in columns))


def states_at(commitments: list[CommitmentEvent], robots: np.ndarray, t: np.ndarray,
              compiled: bool = True) -> np.ndarray:
    """Commitment state code of each (robot, time) query, from the commitment events
    (robots start uncommitted). ``compiled``: searched robot by robot in one compiled
    loop (``abm.compiled.last_states``), the same states as this numpy reference."""
    if not commitments:
        return np.zeros(len(robots), dtype=np.int64)
    ev_t = np.array([c.t for c in commitments])
    ev_robot = np.array([c.robot for c in commitments])
    ev_new = np.array([c.new for c in commitments])
    offset = 2.0 * max(float(ev_t.max()), float(t.max()) if len(t) else 0.0) + 10.0
    keys = ev_robot * offset + ev_t
    order = np.argsort(keys, kind="stable")
    keys, ev_robot, ev_new = keys[order], ev_robot[order], ev_new[order]
    if compiled:
        top = max(int(ev_robot.max()), int(robots.max()) if len(robots) else 0) + 2
        block = np.searchsorted(ev_robot, np.arange(top))
        return last_states(keys, block, ev_new.astype(np.int64),
                           offset, np.asarray(robots, np.int64), np.asarray(t, float))
    # the last event of the same robot at or before t, if any
    k = np.searchsorted(keys, robots * offset + t, side="right") - 1
    valid = (k >= 0) & (ev_robot[np.maximum(k, 0)] == robots)
    return np.where(valid, ev_new[np.maximum(k, 0)], 0)


def contacts_table(log: list, commitments: list[CommitmentEvent], n_robots: int, t_end: float,
                   d: float, v: float, nest_radius: float,
                   initial_state: np.ndarray) -> dict[str, np.ndarray]:
    """The columns of the contacts table (sql/schema.sql) of one run."""
    data = _Tracks(robot_tracks(log, n_robots), t_end)
    i, j, start, end, seg_i, seg_j = _contacts(data, t_end, d, v)
    i, j = i.astype(np.int64), j.astype(np.int64)
    xi, yi = data.points(i, start, seg_i)
    xj, yj = data.points(j, start, seg_j)
    both = states_at(commitments, np.concatenate((i, j)), np.concatenate((start, start)))
    state_i = np.where(initial_state[i] > 0, initial_state[i], both[:len(i)])
    state_j = np.where(initial_state[j] > 0, initial_state[j], both[len(i):])
    names = pa.array(list(STATE_NAMES))
    r2 = nest_radius * nest_radius
    return {
        "robot_i": i.astype(np.int32),
        "robot_j": j.astype(np.int32),
        "t_start": start,
        "t_end": end,
        "state_i": pa.DictionaryArray.from_arrays(state_i.astype(np.int32), names),
        "state_j": pa.DictionaryArray.from_arrays(state_j.astype(np.int32), names),
        "in_nest_i": xi * xi + yi * yi < r2,
        "in_nest_j": xj * xj + yj * yj < r2,
    }
