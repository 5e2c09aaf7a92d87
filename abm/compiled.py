"""Compiled kernels (Numba) for the loops numpy can only do with many passes and
temporaries. Each kernel computes, operation for operation, what the numpy code it
replaces computes (the same IEEE double arithmetic in the same order, no fused
multiply-add, no fast-math), so its results are the same to the bit; the numpy code
stays as the reference the tests compare with.

Compiled on first use and cached beside this file (``cache=True``), so a process pays
the compilation once per machine and a later one only loads it.

The engine's sines, cosines, tangents, arctangents and powers of arrays come from here
(``cos_sin``, ``wrapped_cauchy``, ``stable_variates``), one C-library call per element:
numpy's own loops for these use a vector library (SVML) on processors with AVX-512 and
the C library elsewhere, which differ in the last bit, so a seed would give other runs on
another machine. Numba's use of SVML (when Intel's runtime is installed) is turned off
for the same reason, before Numba is first imported.
"""

from __future__ import annotations

import math
import os

os.environ.setdefault("NUMBA_DISABLE_INTEL_SVML", "1")  # (read when Numba is imported)

import numpy as np  # noqa: E402
from numba import njit  # noqa: E402

MERGE_EPS = 1e-9  # touching in-range parts closer than this are one contact


@njit(cache=True, inline="always")
def _solve(segs, si, sj, p0, p1, dd):
    """``abm.contacts._in_range`` for one piece: (hit, start, end)."""
    t0i, x0i, y0i, vxi, vyi = segs[si, 0], segs[si, 1], segs[si, 2], segs[si, 3], segs[si, 4]
    t0j, x0j, y0j, vxj, vyj = segs[sj, 0], segs[sj, 1], segs[sj, 2], segs[sj, 3], segs[sj, 4]
    dti = p0 - t0i
    dtj = p0 - t0j
    px = (x0i - x0j) + (vxi * dti - vxj * dtj)
    py = (y0i - y0j) + (vyi * dti - vyj * dtj)
    dvx = vxi - vxj
    dvy = vyi - vyj
    a = dvx * dvx + dvy * dvy
    b = px * dvx + py * dvy
    c = px * px + py * py - dd
    disc = b * b - a * c
    moving = a > 0
    if moving:
        if not disc > 0:
            return False, 0.0, 0.0
    elif not c < 0:
        return False, 0.0, 0.0
    length = p1 - p0
    root = np.sqrt(max(disc, 0.0))
    if moving:
        s1 = (-b - root) / a
        s2 = (-b + root) / a
    else:  # within d and not moving apart: the whole piece
        s1 = 0.0
        s2 = length
    if s1 < 0.0:
        s1 = 0.0
    if s2 > length:
        s2 = length
    if s2 > s1:
        return True, p0 + s1, p0 + s2
    return False, 0.0, 0.0


@njit(cache=True)
def exact_spans(segs, flat, width, grid, ci, cj, w0, w1, d):
    """``abm.contacts._exact`` in one pass: the maximal in-range intervals within every
    candidate span of a pair, those of the spans solved as one piece first, then those of
    the spans cut at the robots' breakpoints, each in span order. Returns starts, ends,
    span index and the segments of i and j at each interval's start."""
    n = len(ci)
    n_simple = 0
    n_pieces = 0
    for s in range(n):
        ri, rj = ci[s] * width, cj[s] * width
        inner_i = flat[ri + w1[s]] - flat[ri + w0[s]]
        inner_j = flat[rj + w1[s]] - flat[rj + w0[s]]
        if inner_i == 0 and inner_j == 0:
            n_simple += 1
        else:
            n_pieces += 1 + inner_i + inner_j
    total = n_simple + n_pieces
    starts = np.empty(total)
    ends = np.empty(total)
    span = np.empty(total, np.int64)
    seg_i = np.empty(total, np.int64)
    seg_j = np.empty(total, np.int64)
    dd = d * d
    k = 0  # the spans solved as one piece: one interval at most each
    for s in range(n):
        ri, rj = ci[s] * width, cj[s] * width
        fi, fj = flat[ri + w0[s]], flat[rj + w0[s]]
        if flat[ri + w1[s]] != fi or flat[rj + w1[s]] != fj:
            continue
        hit, a, b = _solve(segs, fi, fj, grid[w0[s]], grid[w1[s]], dd)
        if hit:
            starts[k], ends[k], span[k], seg_i[k], seg_j[k] = a, b, s, fi, fj
            k += 1
    cut = 0  # the spans cut into pieces so far (the order key of abm.contacts._pieces)
    for s in range(n):
        ri, rj = ci[s] * width, cj[s] * width
        fi, fj = flat[ri + w0[s]], flat[rj + w0[s]]
        li, lj = flat[ri + w1[s]], flat[rj + w1[s]]
        if li == fi and lj == fj:
            continue
        lo, hi = grid[w0[s]], grid[w1[s]]
        scale = hi - lo
        base = float(cut)
        cut += 1
        # the breakpoints of i (rows fi + 1 .. li) and j (fj + 1 .. lj), merged by the
        # order key base + frac * 0.999 (i first on a tie), as the stable sort does
        ni, nj = fi + 1, fj + 1
        cur_i, cur_j = fi, fj
        t = lo
        open_ = False
        o_start = o_end = o_last = 0.0
        o_i = o_j = 0
        while True:
            # the keys grow with the times, so i comes first unless j's time is earlier;
            # only then can a tie of keys (i first) disagree with the times
            label = 0
            if ni <= li:
                label = 1
            if nj <= lj:
                if label == 0:
                    label = 2
                else:
                    tj, ti = segs[nj, 0], segs[ni, 0]
                    if tj < ti:
                        key_i = base + min(max((ti - lo) / scale, 0.0), 1.0) * 0.999
                        key_j = base + min(max((tj - lo) / scale, 0.0), 1.0) * 0.999
                        if key_j < key_i:
                            label = 2
            if label == 1:
                nxt = max(segs[ni, 0], lo)
            elif label == 2:
                nxt = max(segs[nj, 0], lo)
            else:
                nxt = hi
            if nxt > t:  # the piece [t, nxt] on segments cur_i, cur_j
                hit, a, b = _solve(segs, cur_i, cur_j, t, nxt, dd)
                if hit:
                    if open_ and not a > o_last + MERGE_EPS:
                        o_end = max(o_end, b)
                    else:
                        if open_:
                            starts[k], ends[k], span[k], seg_i[k], seg_j[k] = (
                                o_start, o_end, s, o_i, o_j)
                            k += 1
                        open_ = True
                        o_start, o_end, o_i, o_j = a, b, cur_i, cur_j
                    o_last = b
            if label == 0:
                break
            if label == 1:
                cur_i = ni
                ni += 1
            else:
                cur_j = nj
                nj += 1
            t = nxt
        if open_:
            starts[k], ends[k], span[k], seg_i[k], seg_j[k] = o_start, o_end, s, o_i, o_j
            k += 1
    return starts[:k], ends[:k], span[:k], seg_i[:k], seg_j[:k]


@njit(cache=True)
def candidate_codes(x, y, x64, y64, k0, n_windows, cell, near, limit, reach2):
    """``abm.contacts._candidate_chunks`` for one chunk, in one pass: the codes
    ``(i * n + j) * n_windows + window`` (i < j, unsorted) of the windows whose distance
    bound allows a contact. ``x``, ``y``: float32 positions ``(n, frames + 2)`` at
    instants ``k0 - 1 .. k0 + frames`` (NaN past the grid); ``x64``, ``y64``: the float64
    ones ``(n, frames)`` at ``k0 ..``, which place robots in cells of side ``cell``. Each
    pair of a frame within the cells' reach is tested in float32 as the numpy pass tests
    it (``near``, ``limit`` and ``reach2``, the bound on the sum of the two distances,
    are float32), and a window is kept from its nearer end only (its start on a tie).

    A frame's robots are copied in cell order (with their positions at the frame's
    instant and the ones either side), so the pair loop reads memory in sequence: a
    cell's members, then those of the cell above it, then the three cells of the column
    to its right, which are one run of that order."""
    n, frames = x64.shape
    cap = 1024
    out = np.empty(cap, np.int64)
    k = 0
    cx = np.empty(n, np.int64)
    cy = np.empty(n, np.int64)
    ids = np.empty(n, np.int64)
    xs = np.empty((3, n), np.float32)  # (instant before, this instant, after) by cell order
    ys = np.empty((3, n), np.float32)
    mate = np.empty(n, np.int64)  # a robot's pairs within ``near`` at the instant
    mate_sq = np.empty(n, np.float32)
    for f in range(frames):
        c = f + 1  # this frame's column of x, y
        lox, loy = np.inf, np.inf
        for r in range(n):
            lox = min(lox, x64[r, f])
            loy = min(loy, y64[r, f])
        wx = 0
        wy = 0
        for r in range(n):
            cx[r] = int(np.floor((x64[r, f] - lox) / cell))
            cy[r] = int(np.floor((y64[r, f] - loy) / cell))
            wx = max(wx, cx[r] + 1)
            wy = max(wy, cy[r] + 1)
        # robots by cell (a counting sort, robot order within a cell): members of cell q
        # are places head[q]:head[q + 1]
        head = np.zeros(wx * wy + 1, np.int64)
        for r in range(n):
            head[cx[r] * wy + cy[r] + 1] += 1
        for q in range(wx * wy):
            head[q + 1] += head[q]
        fill = head[:-1].copy()
        for r in range(n):
            q = cx[r] * wy + cy[r]
            a = fill[q]
            fill[q] += 1
            ids[a] = r
            for m in range(3):
                xs[m, a] = x[r, c - 1 + m]
                ys[m, a] = y[r, c - 1 + m]
        # each pair once: within a cell (after the member), with the cell above, and with
        # the cells (gx + 1, gy - 1 .. gy + 1); the tests are symmetric in the two robots
        # (a difference negated squares to the same float), so the pair is (i, j), i < j
        for gx in range(wx):
            for gy in range(wy):
                q = gx * wy + gy
                up = head[q + 2] if gy + 1 < wy else head[q + 1]
                if gx + 1 < wx:
                    p = q + wy
                    r0 = head[p - 1] if gy > 0 else head[p]
                    r1 = head[p + 2] if gy + 1 < wy else head[p + 1]
                else:
                    r0 = r1 = 0
                for a in range(head[q], head[q + 1]):
                    # the pairs within ``near`` at this instant, without a branch
                    ax, ay = xs[1, a], ys[1, a]
                    m = 0
                    for part in range(2):
                        b0, b1 = (a + 1, up) if part == 0 else (r0, r1)
                        for b in range(b0, b1):
                            dx = xs[1, b] - ax
                            dy = ys[1, b] - ay
                            sq = dx * dx + dy * dy
                            mate[m] = b
                            mate_sq[m] = sq
                            m += sq <= near
                    if k + 2 * m > cap:
                        cap = max(2 * cap, k + 2 * m)
                        grown = np.empty(cap, np.int64)
                        grown[:k] = out[:k]
                        out = grown
                    # then the window starting here and the one ending here, kept
                    # (written, and counted) only where the bound allows a contact
                    for e in range(m):
                        b = mate[e]
                        sq = mate_sq[e]
                        root = np.sqrt(sq)
                        dx = xs[2, b] - xs[2, a]
                        dy = ys[2, b] - ys[2, a]
                        after = dx * dx + dy * dy
                        dx = xs[0, b] - xs[0, a]
                        dy = ys[0, b] - ys[0, a]
                        before = dx * dx + dy * dy
                        fine = sq <= limit
                        code = (min(ids[a], ids[b]) * n + max(ids[a], ids[b])) * n_windows
                        out[k] = code + k0 + f
                        k += fine & (after <= limit) & (sq <= after) & (
                            root + np.sqrt(after) <= reach2)
                        out[k] = code + k0 + f - 1
                        k += fine & (before <= limit) & (sq < before) & (
                            np.sqrt(before) + root <= reach2)
    return out[:k]



@njit(cache=True)
def code_runs(code, n_windows):
    """``abm.contacts._runs`` of sorted candidate codes (one window each), in one pass:
    the runs of consecutive windows of one pair, as (pair, first window, window past the
    last). A run ends at a pair's last window: the division is made once a run, not once
    a code."""
    m = len(code)
    pair = np.empty(m, np.int64)
    w0 = np.empty(m, np.int64)
    w1 = np.empty(m, np.int64)
    k = -1
    end = 0  # the code past the current run
    bound = 0  # the first code of the next pair
    for a in range(m):
        c = code[a]
        if k < 0 or c != end or c >= bound:
            k += 1
            pair[k] = c // n_windows
            bound = (pair[k] + 1) * n_windows
            w0[k] = c - pair[k] * n_windows
        end = c + 1
        w1[k] = end - pair[k] * n_windows
    return pair[:k + 1], w0[:k + 1], w1[:k + 1]


@njit(cache=True)
def join_runs(open_p, open_w0, open_w1, run_p, run_w0, run_w1, next_first):
    """Join a chunk's runs of candidate windows (pair, first window, window past the
    last; sorted by pair, then window) to the runs still open from the chunks before (at
    most one a pair, sorted by pair): a run starting where an open run of its pair ends
    continues it. Returns the runs closed now, in pair order (those that end before
    ``next_first``, the first window a later chunk can hold), and the runs left open."""
    m = len(open_p) + len(run_p)
    out_p = np.empty(m, np.int64)
    out_w0 = np.empty(m, np.int64)
    out_w1 = np.empty(m, np.int64)
    keep_p = np.empty(m, np.int64)
    keep_w0 = np.empty(m, np.int64)
    keep_w1 = np.empty(m, np.int64)
    n_out = 0
    n_keep = 0
    a = 0
    b = 0
    while a < len(open_p) or b < len(run_p):
        if b == len(run_p) or (a < len(open_p) and open_p[a] < run_p[b]):
            p, w0, w1 = open_p[a], open_w0[a], open_w1[a]  # not continued here
            a += 1
        else:
            p, w0, w1 = run_p[b], run_w0[b], run_w1[b]
            if a < len(open_p) and open_p[a] == p and open_w1[a] == w0:
                w0 = open_w0[a]  # continues the open run of its pair
                a += 1
            elif a < len(open_p) and open_p[a] == p:
                # the open run of the pair ends before this one starts, so a window in
                # between is not a candidate: it is closed, and goes first
                out_p[n_out], out_w0[n_out], out_w1[n_out] = p, open_w0[a], open_w1[a]
                n_out += 1
                a += 1
            b += 1
        if w1 >= next_first:
            keep_p[n_keep], keep_w0[n_keep], keep_w1[n_keep] = p, w0, w1
            n_keep += 1
        else:
            out_p[n_out], out_w0[n_out], out_w1[n_out] = p, w0, w1
            n_out += 1
    return (out_p[:n_out], out_w0[:n_out], out_w1[:n_out], keep_p[:n_keep], keep_w0[:n_keep],
            keep_w1[:n_keep])


@njit(cache=True)
def track_points(key_t1, start, t0, t1, x0, y0, vx, vy, offset, robots, t, guess):
    """``abm.contacts._Tracks.positions(robots, t, rows)`` with the rows of
    ``_Tracks.index(robots, t, guess)``, in one pass: each guess checked as ``index``
    checks it, the track searched where it is wrong."""
    m = len(robots)
    x = np.empty(m)
    y = np.empty(m)
    for q in range(m):
        r = robots[q]
        key = t[q] + r * offset
        g = guess[q]
        if key_t1[g] >= key and (g == 0 or key_t1[g - 1] < key):
            i = g
        else:
            i = np.searchsorted(key_t1, key)
        i = min(i, start[r + 1] - 1)
        dt = min(t[q] - t0[i], t1[i] - t0[i])
        x[q] = x0[i] + vx[i] * dt
        y[q] = y0[i] + vy[i] * dt
    return x, y


@njit(cache=True)
def last_states(keys, block, ev_new, offset, robots, t):
    """``abm.contacts.states_at``'s search, robot by robot: ``keys`` are the events'
    ``robot * offset + t``, sorted, robot ``r``'s at ``block[r]:block[r + 1]``. The
    state after the last event of the robot whose key is at or before the query's (the
    last key of all at or before it, when it is the robot's: the keys of other robots
    are apart by about ``offset / 2``), 0 (uncommitted) when there is none."""
    m = len(robots)
    out = np.empty(m, np.int64)
    for q in range(m):
        r = robots[q]
        key = r * offset + t[q]
        lo, hi = block[r], block[r + 1]
        k = lo + np.searchsorted(keys[lo:hi], key, side="right")
        out[q] = ev_new[k - 1] if k > lo else 0
    return out


# ---------------------------------------------------------------- motion (abm/motion.py)
@njit(cache=True)
def go_via(t, x, y, h, px, py, dist, pauses, v, omega):
    """``abm.motion.go_via_rows`` as a segment array: for each waypoint ``(px[i],
    py[i])``, at distance ``dist[i]`` from the one before (``math.hypot``'s, computed by
    the caller: Python's own algorithm, which the C library's ``hypot`` need not equal),
    rotate the shortest way to face it, go straight to it, then pause ``pauses[i]`` s
    where that is positive (``pauses`` empty: no pauses). The same operations in the same
    order, with Python's float modulo for the angle wrap."""
    n = len(px)
    rows = 2 * n
    for i in range(len(pauses)):
        if pauses[i] > 0.0:
            rows += 1
    seg = np.empty((rows, 9))
    k = 0
    two_pi = 2.0 * math.pi
    for i in range(n):
        tx, ty = px[i], py[i]
        target_h = math.atan2(ty - y, tx - x) if dist[i] > 0 else h
        turn = (target_h - h + math.pi) % two_pi - math.pi
        t1 = t + abs(turn) / omega
        nh = h + turn
        t2 = t1 + dist[i] / v
        seg[k, 0], seg[k, 1], seg[k, 2], seg[k, 3], seg[k, 4] = t, t1, x, y, h
        seg[k, 5], seg[k, 6] = 0.0, 0.0
        seg[k, 7] = math.copysign(omega, turn) if turn else 0.0
        seg[k, 8] = 0.0  # ROTATE
        k += 1
        seg[k, 0], seg[k, 1], seg[k, 2], seg[k, 3], seg[k, 4] = t1, t2, x, y, nh
        seg[k, 5], seg[k, 6], seg[k, 7], seg[k, 8] = v * math.cos(nh), v * math.sin(nh), 0.0, 1.0
        k += 1
        t = t2
        x, y, h = tx, ty, h + turn
        if len(pauses) and pauses[i] > 0.0:
            seg[k, 0], seg[k, 1], seg[k, 2], seg[k, 3], seg[k, 4] = t, t + pauses[i], x, y, h
            seg[k, 5], seg[k, 6], seg[k, 7], seg[k, 8] = 0.0, 0.0, 0.0, 0.0
            k += 1
            t += pauses[i]
    return seg


@njit(cache=True)
def segment_entries(seg, first, step, cx, cy, radius, after, eps):
    """``abm.motion.segment_entry`` of rows ``first, first + step, ..`` of ``seg`` into the
    disc ``(cx, cy, radius)``, and where: ``(t, x, y)`` of each (``t`` inf: no entry, or
    one not before the row's end). The point is ``behaviour.entry``'s arithmetic."""
    m = (len(seg) - first + step - 1) // step if len(seg) > first else 0
    te = np.full(m, np.inf)
    ex = np.zeros(m)
    ey = np.zeros(m)
    rr = radius * radius
    for q in range(m):
        i = first + q * step
        vx, vy = seg[i, 5], seg[i, 6]
        a = vx * vx + vy * vy
        if a == 0.0:
            continue
        dx, dy = seg[i, 2] - cx, seg[i, 3] - cy
        b = dx * vx + dy * vy
        c = dx * dx + dy * dy - rr
        disc = b * b - a * c
        if disc <= 0.0 or b >= 0.0:
            continue
        s = (-b - math.sqrt(disc)) / a
        t = seg[i, 0] + s
        if s <= eps or t > seg[i, 1] or t <= after or not t < seg[i, 1]:
            continue
        te[q] = t
        s = t - seg[i, 0]
        ex[q] = seg[i, 2] + vx * s
        ey[q] = seg[i, 3] + vy * s
    return te, ex, ey


_T27 = 134217729.0  # 2 ** 27 + 1: Veltkamp's splitting constant


@njit(cache=True, inline="always")
def _norm_term(x, csum, f1, f2, f3):
    """One scaled term of ``py_hypot``'s sum of squares: ``x``'s square as the sum of
    three exact products of its halves, each added with its rounding error kept."""
    t = x * _T27
    hi = t - (t - x)
    lo = x - hi
    x = hi * hi
    old = csum
    csum += x
    f1 += (old - csum) + x
    x = 2.0 * hi * lo
    old = csum
    csum += x
    f2 += (old - csum) + x
    f3 += lo * lo
    return csum, f1, f2, f3


@njit(cache=True)
def py_hypot(x, y):
    """Python's ``math.hypot(x, y)`` (CPython 3.11's ``vector_norm``), to the bit: the
    C library's ``hypot``, which Numba calls, differs from it in the last bit in about
    0.6 % of cases. Both magnitudes are scaled by the larger one's power of two, their
    squares summed in extended precision, and the root corrected once; a subnormal larger
    magnitude is divided by instead. Tests compare it with Python's on tens of millions of
    pairs over the whole range of doubles."""
    x = abs(x)
    y = abs(y)
    big = 0.0  # (a NaN is never the larger: an infinity wins over it)
    if x > big:
        big = x
    if y > big:
        big = y
    if math.isinf(big):
        return big
    if math.isnan(x) or math.isnan(y):
        return math.nan
    if big == 0.0:
        return big
    e = math.frexp(big)[1]
    csum, f1, f2, f3 = 1.0, 0.0, 0.0, 0.0
    if e < -1023:  # (the scale 2 ** -e would overflow)
        for v in (x / big, y / big):
            v = v * v
            old = csum
            csum += v
            f1 += (old - csum) + v
        return big * math.sqrt(csum - 1.0 + f1)
    scale = math.ldexp(1.0, -e)
    csum, f1, f2, f3 = _norm_term(x * scale, csum, f1, f2, f3)
    csum, f1, f2, f3 = _norm_term(y * scale, csum, f1, f2, f3)
    h = math.sqrt(csum - 1.0 + (f1 + f2 + f3))
    t = h * _T27  # the differential correction: subtract h squared, exactly
    hi = t - (t - h)
    lo = h - hi
    v = -hi * hi
    old = csum
    csum += v
    f1 += (old - csum) + v
    v = -2.0 * hi * lo
    old = csum
    csum += v
    f2 += (old - csum) + v
    v = -lo * lo
    old = csum
    csum += v
    f3 += (old - csum) + v
    v = csum - 1.0 + (f1 + f2 + f3)
    return (h + v / (2.0 * h)) / scale


@njit(cache=True)
def py_hypots(x, y):
    """``py_hypot`` of each pair (the tests' entry point)."""
    out = np.empty(len(x))
    for i in range(len(x)):
        out[i] = py_hypot(x[i], y[i])
    return out


# columns of ``loop_rounds``' per-round output
ROUND_T0, ROUND_TE, ROUND_EX, ROUND_EY, ROUND_SX, ROUND_SY, ROUND_OUT_T1 = range(7)


@njit(cache=True)
def loop_rounds(t, x, y, h, discs, source, xs, ys, vstate, reads, rstate, p_read,
                max_rounds, v, omega, edge, out):
    """``Foraging.loop_plan``'s rounds under uniform visit points and no pauses: for each
    round a point uniform in disc ``source`` of ``discs`` (rows ``(cx, cy, radius)``)
    then one in the nest's, row 0 (``xs``, ``ys``, the robot's ``AheadDiscPoints``
    buffers, from ``vstate``'s next index on), and, when ``p_read`` is not negative, a
    uniform from ``reads`` (the robot's nest stream, an ``AheadUniforms``) that ends the
    chain with a read if below ``p_read``; at most ``max_rounds`` rounds. The callers have
    drawn enough ahead. The legs' lengths are ``py_hypot``'s, the rows ``go_via``'s, and
    each outward run's entry into the source ``segment_entries``'.

    Returns the segments, the number of rounds and whether the last one reads; ``out``
    gets each round's start, its outward run's entry (``ROUND_TE`` inf: none), its source
    point, and its outward run's end."""
    return _loop_rounds(t, x, y, h, discs, source, xs, ys, vstate, reads, rstate, p_read,
                        max_rounds, v, omega, edge, out)


@njit(cache=True, inline="always")
def _loop_rounds(t, x, y, h, discs, source, xs, ys, vstate, reads, rstate, p_read,
                 max_rounds, v, omega, edge, out):
    """``loop_rounds``."""
    scx, scy, s_r = discs[source, 0], discs[source, 1], discs[source, 2]
    ncx, ncy, n_r = discs[0, 0], discs[0, 1], discs[0, 2]
    i = vstate[0]
    j = rstate[0]
    k = 0
    read = False
    while not read and k < max_rounds:
        out[k, ROUND_SX] = scx + s_r * xs[i]
        out[k, ROUND_SY] = scy + s_r * ys[i]
        out[k, ROUND_EX] = ncx + n_r * xs[i + 1]  # (the nest point, until the entry)
        out[k, ROUND_EY] = ncy + n_r * ys[i + 1]
        i += 2
        k += 1
        if p_read >= 0.0:
            read = reads[j] < p_read
            j += 1
    vstate[0] = i
    rstate[0] = j
    px = np.empty(2 * k)
    py = np.empty(2 * k)
    dist = np.empty(2 * k)
    qx, qy = x, y
    for q in range(k):
        sx, sy = out[q, ROUND_SX], out[q, ROUND_SY]
        nx, ny = out[q, ROUND_EX], out[q, ROUND_EY]
        px[2 * q], py[2 * q], px[2 * q + 1], py[2 * q + 1] = sx, sy, nx, ny
        dist[2 * q] = py_hypot(sx - qx, sy - qy)
        dist[2 * q + 1] = py_hypot(nx - sx, ny - sy)
        qx, qy = nx, ny
    seg = go_via(t, x, y, h, px, py, dist, np.empty(0), v, omega)
    te, ex, ey = segment_entries(seg, 1, 4, scx, scy, s_r, -math.inf, edge)
    for q in range(k):
        out[q, ROUND_T0] = seg[4 * q, 0]
        out[q, ROUND_TE], out[q, ROUND_EX], out[q, ROUND_EY] = te[q], ex[q], ey[q]
        out[q, ROUND_OUT_T1] = seg[4 * q + 1, 1]
    return seg, k, read


@njit(cache=True)
def walk(t, x, y, h, turns, runs, v, omega):
    """``abm.motion.walk``: the headings ``h + cumsum(turns)`` (a running sum, as numpy's
    cumulative sum adds), their C-library cosines and sines (``cos_sin``), then the rows
    (``walk_rows``), in one call."""
    n = len(turns)
    heading = np.empty(n)
    if n:
        acc = turns[0]
        heading[0] = h + acc
        for i in range(1, n):
            acc += turns[i]
            heading[i] = h + acc
    cos_h, sin_h = cos_sin(heading)
    return walk_rows(t, x, y, turns, runs, heading, cos_h, sin_h, v, omega)


# Columns of a segment row: T0, T1, X0, Y0, H0, VX, VY, W, KIND; kinds ROTATE 0, STRAIGHT 1.
@njit(cache=True)
def walk_rows(t, x, y, turns, runs, heading, cos_h, sin_h, v, omega):
    """``abm.motion.walk`` from its headings and their cosines and sines (numpy's, so
    that the same values enter): the same sums in the same order as its cumulative sums,
    so the same rows to the bit."""
    n = len(turns)
    seg = np.empty((2 * n, 9))
    acc = 0.0  # the cumulative duration
    px = 0.0   # the cumulative displacement
    py = 0.0
    for i in range(n):
        rot = 2 * i
        run = rot + 1
        start = t if i == 0 else seg[rot - 1, 1]
        acc += abs(turns[i]) / omega
        seg[rot, 1] = acc + t
        acc += runs[i]
        seg[run, 1] = acc + t
        seg[rot, 0] = start
        seg[run, 0] = seg[rot, 1]
        x0 = x if i == 0 else x + px
        y0 = y if i == 0 else y + py
        step = v * runs[i]
        px += step * cos_h[i]
        py += step * sin_h[i]
        seg[rot, 2] = x0
        seg[run, 2] = x0
        seg[rot, 3] = y0
        seg[run, 3] = y0
        seg[rot, 4] = heading[i] - turns[i]
        seg[run, 4] = heading[i]
        seg[rot, 5] = 0.0
        seg[rot, 6] = 0.0
        seg[run, 5] = v * cos_h[i]
        seg[run, 6] = v * sin_h[i]
        seg[rot, 7] = np.sign(turns[i]) * omega
        seg[run, 7] = 0.0
        seg[rot, 8] = 0.0
        seg[run, 8] = 1.0
    return seg


@njit(cache=True)
def first_entry_rows(seg, centres, radii, areas, after, before, edge):
    """``abm.motion.first_entry`` into the areas ``areas`` (rows of ``centres`` and
    ``radii``): (found, t, place of the area in ``areas``, x, y), the earliest entry (the
    first in (row, area) order on a tie, as ``argmin`` takes it), after the same
    bounding-square test."""
    m = len(seg)
    x_lo, x_hi = seg[0, 2], seg[0, 2]
    y_lo, y_hi = seg[0, 3], seg[0, 3]
    for i in range(1, m):
        x_lo = min(x_lo, seg[i, 2])
        x_hi = max(x_hi, seg[i, 2])
        y_lo = min(y_lo, seg[i, 3])
        y_hi = max(y_hi, seg[i, 3])
    dt = seg[m - 1, 1] - seg[m - 1, 0]
    xe = seg[m - 1, 2] + seg[m - 1, 5] * dt
    ye = seg[m - 1, 3] + seg[m - 1, 6] * dt
    x_lo, x_hi = min(x_lo, xe), max(x_hi, xe)
    y_lo, y_hi = min(y_lo, ye), max(y_hi, ye)
    near = False
    for k in range(len(areas)):
        a = areas[k]
        reach = radii[a] + 1e-6
        if not (x_hi < centres[a, 0] - reach or x_lo > centres[a, 0] + reach
                or y_hi < centres[a, 1] - reach or y_lo > centres[a, 1] + reach):
            near = True
            break
    best = np.inf
    bi, bj, bs = -1, -1, 0.0
    if not near:
        return False, best, bj, 0.0, 0.0
    for i in range(m):
        if not (seg[i, 8] == 1.0 and seg[i, 1] > after and seg[i, 0] < before):
            continue
        vx, vy = seg[i, 5], seg[i, 6]
        for j in range(len(areas)):
            area = areas[j]
            dx = seg[i, 2] - centres[area, 0]
            dy = seg[i, 3] - centres[area, 1]
            b = dx * vx + dy * vy
            a = vx * vx + vy * vy
            disc = b * b - a * (dx * dx + dy * dy - radii[area] * radii[area])
            if not (disc > 0.0 and b < 0.0):
                continue
            s = (-b - np.sqrt(disc)) / a
            te = seg[i, 0] + s
            if s > edge and te <= seg[i, 1] and te > after and te < best:
                best, bi, bj, bs = te, i, j, s
    if bi < 0:
        return False, best, bj, 0.0, 0.0
    return True, best, bj, seg[bi, 2] + seg[bi, 5] * bs, seg[bi, 3] + seg[bi, 6] * bs


# ---------------------------------------------------------------- the swarm's pose queries
# (abm/swarm.py: ``cur`` holds each robot's active segment as columns, ``at`` its slot)
@njit(cache=True)
def _search_slot(cur, at, P, ends, r, t):
    """Robot ``r``'s active slot at ``t`` (the first whose end is at or after ``t``, as
    ``argmax`` finds it) and that slot's segment, into ``at`` and ``cur``. The queries
    call it, not inline it (``inline="always"``): inlined, the query of 50 robots took
    3.5 us instead of 1.2, though no search ran."""
    row = ends[r]
    k = 0
    while k < len(row) and not row[k] >= t:
        k += 1
    if k == len(row):  # (argmax of no True)
        k = 0
    at[r] = k
    for c in range(cur.shape[0]):
        cur[c, r] = P[r, k, c]


@njit(cache=True)
def refresh(cur, at, P, ends, t, rows):
    """``Swarm._refresh`` of the robots ``rows``."""
    for m in range(len(rows)):
        r = rows[m]
        if cur[1, r] < t:  # its segment has ended before t (or its plan changed)
            _search_slot(cur, at, P, ends, r, t)


@njit(cache=True)
def _positions_into(cur, at, P, ends, t, rows, x, y):
    """``x[m], y[m]``: robot ``rows[m]``'s position at ``t``, its segment refreshed, then
    ``x0 + vx (t - t0)``, ``y0 + vy (t - t0)``."""
    for m in range(len(rows)):
        r = rows[m]
        if cur[1, r] < t:
            _search_slot(cur, at, P, ends, r, t)
        dt = t - cur[0, r]
        x[m] = cur[2, r] + cur[5, r] * dt
        y[m] = cur[3, r] + cur[6, r] * dt


@njit(cache=True)
def positions(cur, at, P, ends, t, rows):
    """``Swarm.positions(t, rows)``, into new arrays."""
    x = np.empty(len(rows))
    y = np.empty(len(rows))
    _positions_into(cur, at, P, ends, t, rows, x, y)
    return x, y


@njit(cache=True)
def hearers(cur, at, P, ends, t, rows, loc, d2, listen, speakers_hear, xy, out):
    """One control step's receptions (abm/speaking.py). Writes the positions of the
    robots ``rows`` at ``t`` (as ``positions``) into ``xy[0]`` and ``xy[1]``, and the
    candidates in range of the speakers ``rows[loc]``, in candidate order, into ``out``:
    ``out[0, :h]`` their places in ``rows``, ``out[1, :h]`` how many speakers each hears,
    ``out[2:].ravel()[:o]`` those speakers, concatenated (places in ``loc``, in speaker
    order), and their positions into ``xy[2, :h]`` and ``xy[3, :h]``; returns ``(h, o)``.
    A robot hears a speaker within ``d2`` (squared, strict) of it, never itself; it hears
    only when ``listen[robot]``, and a speaker of the step hears the others only with
    ``speakers_hear``. The arithmetic of the numpy form, ``(x[loc, None] - x) ** 2 +
    (y[loc, None] - y) ** 2 < d2``. The buffers are the caller's (no array is made per
    step): ``xy`` of shape ``(4, >= n)``, ``out`` ``(2 + k, >= n)``."""
    n, k = len(rows), len(loc)
    x, y = xy[0], xy[1]
    _positions_into(cur, at, P, ends, t, rows, x, y)
    options = out[2:].reshape(-1)  # (a view: the rows are contiguous)
    n_heard = 0
    n_opt = 0
    for m in range(n):
        if not listen[rows[m]]:
            continue
        if not speakers_hear:
            speaks = False
            for j in range(k):
                if loc[j] == m:
                    speaks = True
            if speaks:
                continue
        first = n_opt
        for j in range(k):
            s = loc[j]
            if s == m:
                continue
            dx = x[s] - x[m]
            dy = y[s] - y[m]
            if dx * dx + dy * dy < d2:
                options[n_opt] = j
                n_opt += 1
        if n_opt > first:
            out[0, n_heard] = m
            out[1, n_heard] = n_opt - first
            xy[2, n_heard] = x[m]
            xy[3, n_heard] = y[m]
            n_heard += 1
    return n_heard, n_opt


@njit(cache=True)
def lone_receptions(cur, at, P, ends, times, speakers, d2, x, y, ints, floats):
    """The receptions of control steps of one speaker each (abm/speaking.py, ``_batch``):
    step ``k`` at ``times[k]`` (increasing), its speaker ``speakers[k]``, every robot a
    listener. For each step, ``hearers`` of that one speaker over all robots (the
    positions of all at ``times[k]`` into ``x`` and ``y``, then those within ``d2``,
    squared and strict, of the speaker, never itself, in robot order), into the caller's
    buffers: ``ints[0, k]`` how many hear in step ``k``, ``ints[1, :h]`` the hearers of
    every step one after the other, ``floats[0, k], floats[1, k]`` the position of step
    ``k``'s speaker, ``floats[2, :h], floats[3, :h]`` the hearers'. Returns ``h``; the
    buffers hold ``len(x) * len(times)``. The same floats as ``hearers``."""
    n = len(x)
    rows = np.arange(n)
    o = 0
    for k in range(len(times)):
        _positions_into(cur, at, P, ends, times[k], rows, x, y)
        s = speakers[k]
        floats[0, k] = x[s]
        floats[1, k] = y[s]
        first = o
        for i in range(n):
            if i == s:
                continue
            dx = x[s] - x[i]
            dy = y[s] - y[i]
            if dx * dx + dy * dy < d2:
                ints[1, o] = i
                floats[2, o] = x[i]
                floats[3, o] = y[i]
                o += 1
        ints[0, k] = o - first
    return o


@njit(cache=True)
def senders(cur, at, P, ends, t, rows, reader, d2, nest_x, nest_y, r_nest2, anywhere,
            working):
    """The robots a nest reader can read (abm/interactions.py): the positions ``x, y`` of
    the robots ``rows`` at ``t`` (as ``positions``) and the places in ``rows`` of those
    within ``d2`` (squared, strict) of the reader ``rows[reader]``, inside the nest unless
    ``anywhere``, working, the reader excluded. The arithmetic of the numpy form,
    ``(x - rx) ** 2 + (y - ry) ** 2 < d2``, ``dx * dx + dy * dy < r_nest2``."""
    x, y = positions(cur, at, P, ends, t, rows)
    found, k = _sender_places(x, y, rows, reader, d2, nest_x, nest_y, r_nest2, anywhere,
                              working)
    return found[:k], x, y


@njit(cache=True, inline="always")
def _sender_places(x, y, rows, reader, d2, nest_x, nest_y, r_nest2, anywhere, working):
    """``senders``' test on the positions ``x, y`` of ``rows``: the places of the senders
    in the first ``k`` entries of ``found``; ``(found, k)``."""
    rx, ry = x[reader], y[reader]
    found = np.empty(len(rows), np.int64)
    k = 0
    for m in range(len(rows)):
        dx = x[m] - rx
        dy = y[m] - ry
        if not dx * dx + dy * dy < d2 or m == reader or not working[rows[m]]:
            continue
        if not anywhere:
            ex = x[m] - nest_x
            ey = y[m] - nest_y
            if not ex * ex + ey * ey < r_nest2:
                continue
        found[k] = m
        k += 1
    return found, k


# what ``nest_read`` found (``NestCommunication.visit_end``): its first return value
READ_NONE, READ_LOST, READ_NOTHING, READ_RECRUITED, READ_INHIBITED = range(5)


@njit(cache=True, inline="always")
def _read_one(x, y, rows, reader, d2, nest_x, nest_y, r_nest2, anywhere, working, ubuf,
              ustate, state, loss, p_rho, p_sigma, uncommitted):
    """``nest_read`` on the positions ``x, y`` of the candidates ``rows``, the reader at
    ``rows[reader]``."""
    found, k = _sender_places(x, y, rows, reader, d2, nest_x, nest_y, r_nest2, anywhere,
                              working)
    if k == 0:
        return READ_NONE, -1, 0.0, 0.0
    i = ustate[0]  # (``Uniforms.index``)
    m = found[min(int(ubuf[i] * k), k - 1)]
    i += 1
    sender = rows[m]
    if loss > 0.0:
        lost = ubuf[i] < loss
        i += 1
        if lost:
            ustate[0] = i
            return READ_LOST, sender, x[m], y[m]
    code = READ_NOTHING  # (``NestCommunication._respond``)
    mine, theirs = state[rows[reader]], state[sender]
    if theirs != uncommitted:
        if mine == uncommitted:
            if ubuf[i] < p_rho:
                code = READ_RECRUITED
            i += 1
        elif mine != theirs:
            if ubuf[i] < p_sigma:
                code = READ_INHIBITED
            i += 1
    ustate[0] = i
    return code, sender, x[m], y[m]


@njit(cache=True)
def nest_read(cur, at, P, ends, t, rows, reader, d2, nest_x, nest_y, r_nest2, anywhere,
              working, ubuf, ustate, state, loss, p_rho, p_sigma, uncommitted):
    """A nest visit's read (``NestCommunication.visit_end``), in one call: the senders
    reader ``rows[reader]`` can read among ``rows`` (``senders``), the one it reads
    (``Uniforms.index`` of the reader's nest stream, the ``AheadUniforms`` buffer
    ``ubuf``), whether the message is lost (``loss`` positive), and the reader's response
    (``_respond``'s draw against ``p_rho`` or ``p_sigma``), each draw where the Python
    draws it; the callers have drawn 3 ahead. Returns ``(code, sender, x, y)``: a
    ``READ_*`` code, and the sender and its position (``READ_NONE``: no sender)."""
    x, y = positions(cur, at, P, ends, t, rows)
    return _read_one(x, y, rows, reader, d2, nest_x, nest_y, r_nest2, anywhere, working,
                     ubuf, ustate, state, loss, p_rho, p_sigma, uncommitted)


@njit(cache=True)
def nest_read_grid(keys, ids, radius, cell, offset, span, cur, at, P, ends, t, r, d2,
                   nest_x, nest_y, r_nest2, anywhere, working, ubuf, ustate, state, loss,
                   p_rho, p_sigma, uncommitted):
    """``nest_read`` of reader ``r`` over the candidates the cell grid ``keys, ids``
    gives within ``radius`` of it (as ``nest_senders``)."""
    if cur[1, r] < t:
        _search_slot(cur, at, P, ends, r, t)
    dt = t - cur[0, r]
    rows = _near_one(keys, ids, cur[2, r] + cur[5, r] * dt, cur[3, r] + cur[6, r] * dt,
                     radius, cell, offset, span)
    x, y = positions(cur, at, P, ends, t, rows)
    return _read_one(x, y, rows, np.searchsorted(rows, r), d2, nest_x, nest_y, r_nest2,
                     anywhere, working, ubuf, ustate, state, loss, p_rho, p_sigma,
                     uncommitted)


@njit(cache=True)
def nest_arrival(P, ends, cur, at, lens, plan_state, generation, state, working, t_abandon,
                 rows, r, t, now, reads, d2, nest_x, nest_y, r_nest2, anywhere, ubuf, ustate,
                 loss, p_rho, p_sigma, uncommitted, discs, xs, ys, vstate, p_read,
                 max_rounds, v, omega, edge, rotate, out):
    """A committed robot's nest arrival in a swarm without an index (``Foraging.decide``
    of ``NEST_ARRIVAL``, ``Foraging._compiled_nest_arrival``), in one call: its pose
    (``pose``), its read if ``reads`` (``nest_read``), and, when the robot is still
    committed and the read changed nothing, its next chained loop plan (``loop_rounds``,
    ``p_read`` negative: no read draws) capped at its abandonment time, not before
    ``now`` (``Foraging._cap_abandonment``, ``cut``) and installed (``Swarm.set_plan``'s arrays:
    ``install``, the plan's state, generation, length and slot search).

    Returns ``(x, y, h, code, sender, sx, sy, seg, k, plan_reads, t_end, abandons)``:
    the pose; the read's ``READ_*`` code, sender and its position; the plan (``seg``
    empty: none made, the read recruited or inhibited the robot or it is uncommitted),
    its rounds (``out`` as ``loop_rounds`` fills it), whether its last round reads, and
    its end, with whether it ends in an abandonment."""
    n = lens[r] - 1
    x, y, h = pose(P, ends, r, t, n)
    code, sender, sx, sy = READ_NONE, -1, 0.0, 0.0
    if reads:
        px, py = positions(cur, at, P, ends, t, rows)
        code, sender, sx, sy = _read_one(px, py, rows, r, d2, nest_x, nest_y, r_nest2,
                                         anywhere, working, ubuf, ustate, state, loss,
                                         p_rho, p_sigma, uncommitted)
    source = state[r]
    if source == uncommitted or code >= READ_RECRUITED:
        return x, y, h, code, sender, sx, sy, np.empty((0, 9)), 0, False, 0.0, False
    seg, k, plan_reads = _loop_rounds(t, x, y, h, discs, source, xs, ys, vstate, ubuf,
                                      ustate, p_read, max_rounds, v, omega, edge, out)
    t_end = seg[len(seg) - 1, 1]
    abandons = t_abandon[r] < t_end
    if abandons:
        t_end = max(t_abandon[r], now)
        if t_end < seg[len(seg) - 1, 1]:
            seg = cut(seg, t_end)
    plan_state[r] = source
    generation[r] += 1
    install(P, ends, r, seg, lens[r], rotate)
    lens[r] = len(seg) + 1
    at[r] = 0
    cur[1, r] = -np.inf
    return x, y, h, code, sender, sx, sy, seg, k, plan_reads, t_end, abandons


@njit(cache=True)
def _first_slot(ends, r, t):
    """Robot ``r``'s first slot ending at or after ``t`` (the final-pose slot never ends)."""
    row = ends[r]
    k = 0
    while k < len(row) - 1 and not row[k] >= t:
        k += 1
    return k


@njit(cache=True)
def _first_approach(P, ends, ra, rb, t0, t1, d2):
    """``abm.avoidance.Avoidance.first_approach`` of robots ``ra`` and ``rb`` on their
    slots in ``P`` (past a plan's end, its final-pose slot: a robot that holds still): the
    first instant in ``[t0, t1]`` within ``sqrt(d2)`` and getting closer, NaN if none.
    Piece by piece, each piece ending at the first breakpoint of either robot, with the
    pairwise loop's arithmetic."""
    if not t0 < t1:
        return np.nan
    sa = _first_slot(ends, ra, t0)
    sb = _first_slot(ends, rb, t0)
    s0 = t0
    while True:
        t1a = P[ra, sa, 1]
        t1b = P[rb, sb, 1]
        s1 = min(min(t1a, t1b), t1)
        dta = s0 - P[ra, sa, 0]
        dtb = s0 - P[rb, sb, 0]
        vxa, vya = P[ra, sa, 5], P[ra, sa, 6]
        vxb, vyb = P[rb, sb, 5], P[rb, sb, 6]
        px = (P[ra, sa, 2] + vxa * dta) - (P[rb, sb, 2] + vxb * dtb)
        py = (P[ra, sa, 3] + vya * dta) - (P[rb, sb, 3] + vyb * dtb)
        vx = vxa - vxb
        vy = vya - vyb
        b_lin = px * vx + py * vy  # half the rate of change of the squared distance
        c = px * px + py * py - d2
        if c <= 0.0:
            if b_lin < 0.0:
                return s0  # already too close and getting closer
        else:
            a_q = vx * vx + vy * vy
            disc = b_lin * b_lin - a_q * c
            if a_q > 0.0 and disc > 0.0 and b_lin < 0.0:
                s = (-b_lin - math.sqrt(disc)) / a_q
                if s <= s1 - s0:
                    return s0 + max(s, 0.0)
        if s1 >= t1:
            return np.nan
        if t1a <= s1:
            sa += 1
        if t1b <= s1:
            sb += 1
        s0 = s1


@njit(cache=True)
def first_approaches(P, ends, a, b, t0, t1, d2):
    """The first approach of each pair ``(a[k], b[k])`` in ``[t0, t1]`` (NaN: none), as
    ``Avoidance.first_approach`` finds it."""
    when = np.empty(len(a))
    for k in range(len(a)):
        when[k] = _first_approach(P, ends, a[k], b[k], t0, t1, d2)
    return when


@njit(cache=True)
def approaches_all(cur, at, P, ends, t, rows, reach2, t1, d2):
    """``Avoidance.scan`` of all pairs of the robots ``rows`` (sorted; a small swarm's
    scan, without a grid): every pair ``i < j`` within ``sqrt(reach2)`` at ``t``
    (``(x_i - x_j) ** 2 + (y_i - y_j) ** 2 <= reach2``, the order of
    ``abm.spatial.pairs_within``) that approaches in ``[t, t1]``, and when: ``(a, b,
    when)``."""
    n = len(rows)
    x = np.empty(n)
    y = np.empty(n)
    _positions_into(cur, at, P, ends, t, rows, x, y)
    pairs = n * (n - 1) // 2  # (room for every pair: uninitialised, so cheap)
    a = np.empty(pairs, np.int64)
    b = np.empty(pairs, np.int64)
    when = np.empty(pairs)
    k = 0
    for i in range(n):
        for j in range(i + 1, n):
            dx = x[i] - x[j]
            dy = y[i] - y[j]
            if not dx * dx + dy * dy <= reach2:
                continue
            w = _first_approach(P, ends, rows[i], rows[j], t, t1, d2)
            if np.isnan(w):
                continue
            a[k] = rows[i]
            b[k] = rows[j]
            when[k] = w
            k += 1
    return a[:k], b[:k], when[:k]


@njit(cache=True)
def approaches_of(cur, at, P, ends, t, rows, robot, reach2, t1, d2):
    """``Avoidance.scan`` of one robot: the robots of ``rows`` (``robot`` among them or
    not) within ``sqrt(reach2)`` of ``robot`` at ``t`` (``(x - rx) ** 2 + (y - ry) ** 2
    <= reach2``, positions as ``positions``), and the first approach of ``robot`` with
    each of them in ``[t, t1]``; returns those that approach and when, in ``rows``
    order."""
    if cur[1, robot] < t:
        _search_slot(cur, at, P, ends, robot, t)
    dt = t - cur[0, robot]
    rx = cur[2, robot] + cur[5, robot] * dt
    ry = cur[3, robot] + cur[6, robot] * dt
    n = len(rows)
    x = np.empty(n)
    y = np.empty(n)
    _positions_into(cur, at, P, ends, t, rows, x, y)
    who = np.empty(n, np.int64)
    when = np.empty(n)
    k = 0
    for m in range(n):
        rb = rows[m]
        if rb == robot:
            continue
        dx = x[m] - rx
        dy = y[m] - ry
        if not dx * dx + dy * dy <= reach2:
            continue
        w = _first_approach(P, ends, robot, rb, t, t1, d2)
        if not np.isnan(w):
            who[k] = rb
            when[k] = w
            k += 1
    return who[:k], when[:k]


@njit(cache=True)
def area_of(x, y, centres, radii, present, none):
    """``Arena.area_of`` of the points ``(x, y)`` (1-D): the first present area holding
    each point, ``dx * dx + dy * dy < radius * radius``, else ``none``."""
    out = np.empty(len(x), np.int64)
    for m in range(len(x)):
        out[m] = none
        for a in range(len(radii)):
            dx = x[m] - centres[a, 0]
            dy = y[m] - centres[a, 1]
            if present[a] and dx * dx + dy * dy < radii[a] * radii[a]:
                out[m] = a
                break
    return out


@njit(cache=True)
def census(x, y, state, working, centres, radii, present, nest):
    """A snapshot's counts in one pass: robots in states 0, 1 and 2, failed robots, and
    robots in the nest area and in a source area (``area_of``'s test: the first present
    area holding the point; areas after ``nest`` are sources)."""
    n0 = n1 = n2 = failed = in_nest = in_sources = 0
    for m in range(len(x)):
        s = state[m]
        if s == 0:
            n0 += 1
        elif s == 1:
            n1 += 1
        elif s == 2:
            n2 += 1
        if not working[m]:
            failed += 1
        for a in range(len(radii)):
            dx = x[m] - centres[a, 0]
            dy = y[m] - centres[a, 1]
            if present[a] and dx * dx + dy * dy < radii[a] * radii[a]:
                if a == nest:
                    in_nest += 1
                elif a > nest:
                    in_sources += 1
                break
    return n0, n1, n2, failed, in_nest, in_sources


@njit(cache=True)
def census_at(cur, at, P, ends, t, rows, state, working, centres, radii, present, nest):
    """``census`` of the robots ``rows`` at ``t`` (their ``positions``), in one call."""
    x, y = positions(cur, at, P, ends, t, rows)
    return census(x, y, state, working, centres, radii, present, nest)


@njit(cache=True)
def naming_census(words_of, state, uncommitted, counts, holders):
    """The counts of ``NamingGame.snapshot`` in one pass over the robots (``words_of[r,
    s]``: robot ``r``'s words of source ``s``): robots per state into ``counts``, robots
    holding a word of each source into ``holders``; returns the committed robots holding
    a word of their own source, and those holding words of more sources than that."""
    p_m = p_s = 0
    counts[:] = 0
    holders[:] = 0
    for r in range(words_of.shape[0]):
        s = state[r]
        counts[s] += 1
        sources = 0  # (of the sources 1.., whose words it holds)
        for j in range(words_of.shape[1]):
            if words_of[r, j] > 0:
                holders[j] += 1
                if j >= 1:
                    sources += 1
        if s != uncommitted:
            own = 1 if words_of[r, s] > 0 else 0
            p_m += own
            if sources > own:
                p_s += 1
    return p_m, p_s


@njit(cache=True)
def _cell(v, cell, offset):
    """``min(max(floor(v / cell), -offset), offset - 1)`` (abm/spatial.py)."""
    return int(min(max(np.floor(v / cell), -offset), offset - 1))


@njit(cache=True)
def cell_sort(x, y, cell, offset, span):
    """``CellGrid``'s cell keys (abm/spatial.py), ``(cx + offset) * span + (cy + offset)``
    of each point's coordinates as ``_cell`` has them, sorted, and the order of the points
    that sorts them, ties in input order (``np.argsort(keys, kind="stable")``). Points whose
    cells span a range of at most ``4 n + 4096`` cells (a swarm in its arena) are sorted
    by counting, in two passes; others by merge sort."""
    n = len(x)
    cx = np.empty(n, np.int64)
    cy = np.empty(n, np.int64)
    for i in range(n):
        cx[i] = _cell(x[i], cell, offset)
        cy[i] = _cell(y[i], cell, offset)
    keys = (cx + offset) * span + (cy + offset)
    if n == 0:
        return keys, np.empty(0, np.int64)
    x0, x1, y0, y1 = cx.min(), cx.max(), cy.min(), cy.max()
    width = y1 - y0 + 1
    cells = (x1 - x0 + 1) * width
    if cells > 4 * n + 4096:
        order = np.argsort(keys, kind="mergesort")
        return keys[order], order
    start = np.zeros(cells + 1, np.int64)
    for i in range(n):
        start[(cx[i] - x0) * width + (cy[i] - y0) + 1] += 1
    for c in range(cells):
        start[c + 1] += start[c]
    order = np.empty(n, np.int64)
    for i in range(n):  # (in input order: stable)
        c = (cx[i] - x0) * width + (cy[i] - y0)
        order[start[c]] = i
        start[c] += 1
    return keys[order], order


@njit(cache=True)
def cells_near(keys, ids, px, py, radius, cell, offset, span):
    """``CellGrid.near_point`` of each query point ``(px[p], py[p])`` (abm/spatial.py):
    the labels ``ids`` of the points whose sorted cell ``keys`` lie in a cell that the
    disc of ``radius`` around it touches, sorted, and distinct over the query points."""
    n_points = len(px)
    if n_points == 1:
        return _near_one(keys, ids, px[0], py[0], radius, cell, offset, span)
    n_cols = np.empty(n_points, np.int64)
    for p in range(n_points):
        n_cols[p] = _cell(px[p] + radius, cell, offset) - _cell(px[p] - radius, cell, offset) + 1
    lo = np.empty(n_cols.sum(), np.int64)
    hi = np.empty(len(lo), np.int64)
    total = 0
    k = 0
    for p in range(n_points):
        total += _columns(keys, px[p], py[p], radius, cell, offset, span, lo, hi, k, n_cols[p])
        k += n_cols[p]
    return np.unique(_gather(ids, lo, hi, total))


@njit(cache=True)
def _near_one(keys, ids, px, py, radius, cell, offset, span):
    """``cells_near`` of the one point ``(px, py)``: its cells are distinct, so the labels
    found are too; sorted."""
    n = _cell(px + radius, cell, offset) - _cell(px - radius, cell, offset) + 1
    lo = np.empty(n, np.int64)
    hi = np.empty(n, np.int64)
    found = _gather(ids, lo, hi, _columns(keys, px, py, radius, cell, offset, span, lo, hi, 0,
                                          n))
    found.sort()
    return found


@njit(cache=True)
def _columns(keys, px, py, radius, cell, offset, span, lo, hi, k, n):
    """The key ranges ``lo[k + c]:hi[k + c]`` of the ``n`` cell columns that the disc of
    ``radius`` around ``(px, py)`` touches; returns how many points they hold."""
    cx0 = _cell(px - radius, cell, offset) + offset
    cy0 = _cell(py - radius, cell, offset) + offset
    cy1 = _cell(py + radius, cell, offset) + offset
    total = 0
    for c in range(n):
        base = (cx0 + c) * span
        lo[k + c] = np.searchsorted(keys, base + cy0, side="left")
        hi[k + c] = np.searchsorted(keys, base + cy1, side="right")
        if hi[k + c] > lo[k + c]:
            total += hi[k + c] - lo[k + c]
    return total


@njit(cache=True)
def _gather(ids, lo, hi, total):
    """The labels ``ids`` of every range ``lo[k]:hi[k]`` (``total`` of them), in order."""
    found = np.empty(total, ids.dtype)
    m = 0
    for k in range(len(lo)):
        for i in range(lo[k], hi[k]):
            found[m] = ids[i]
            m += 1
    return found


@njit(cache=True)
def nest_senders(keys, ids, radius, cell, offset, span, cur, at, P, ends, t, r, d2, nest_x,
                 nest_y, r_nest2, anywhere, working):
    """The senders reader ``r`` can read at ``t`` through the cell grid ``keys, ids``
    (abm/interactions.py), in one call: ``Swarm.position(r, t)``, the grid's candidates
    within ``radius`` of it (``_near_one``), then ``senders`` over them; the senders in
    robot order and their positions."""
    if cur[1, r] < t:
        _search_slot(cur, at, P, ends, r, t)
    dt = t - cur[0, r]
    rows = _near_one(keys, ids, cur[2, r] + cur[5, r] * dt, cur[3, r] + cur[6, r] * dt,
                     radius, cell, offset, span)
    near, x, y = senders(cur, at, P, ends, t, rows, np.searchsorted(rows, r), d2, nest_x,
                         nest_y, r_nest2, anywhere, working)
    return rows[near], x[near], y[near]


@njit(cache=True)
def step_hearers(keys, ids, radius, cell, offset, span, cur, at, P, ends, t, who, d2, listen,
                 speakers_hear, xy, out):
    """One control step's receptions through the cell grid ``keys, ids`` (abm/speaking.py),
    in one call: the speakers' positions, the grid's candidates within ``radius`` of one of
    them (``cells_near``), the speakers' places among them, then ``hearers`` over them,
    into ``xy`` and ``out`` or, when those are too small, into larger buffers. Returns the
    candidates, the speakers' places, ``hearers``' ``(h, o)`` and the buffers written."""
    k = len(who)
    px = np.empty(k)
    py = np.empty(k)
    _positions_into(cur, at, P, ends, t, who, px, py)
    rows = cells_near(keys, ids, px, py, radius, cell, offset, span)
    loc = np.searchsorted(rows, who)
    n = len(rows)
    if xy.shape[1] < n or out.shape[0] < k + 2:  # (Swarm.hearers' growth)
        xy = np.empty((4, max(n, xy.shape[1])))
        out = np.empty((k + 2, xy.shape[1]), np.int64)
    h, o = hearers(cur, at, P, ends, t, rows, loc, d2, listen, speakers_hear, xy, out)
    return rows, loc, h, o, xy, out


@njit(cache=True)
def install(P, ends, r, seg, old_len, rotate):
    """``Swarm.set_plan``'s copy of plan ``seg`` into robot ``r``'s slots (abm/swarm.py):
    its rows, their ends, the final-pose slot after them (``x0 + vx dt`` at the plan's
    end, a rotation ``rotate`` that never ends) and inf over the ends of the old plan's
    slots past it; returns the plan's largest squared speed."""
    n = seg.shape[0]
    speed2 = 0.0
    for i in range(n):
        for c in range(seg.shape[1]):
            P[r, i, c] = seg[i, c]
        ends[r, i] = seg[i, 1]
        s2 = seg[i, 5] * seg[i, 5] + seg[i, 6] * seg[i, 6]
        if s2 > speed2:
            speed2 = s2
    t0, t1 = seg[n - 1, 0], seg[n - 1, 1]
    dt = t1 - t0 if t1 < np.inf else 0.0  # (a hold plan never ends)
    P[r, n, 0] = t1
    P[r, n, 1] = np.inf
    P[r, n, 2] = seg[n - 1, 2] + seg[n - 1, 5] * dt
    P[r, n, 3] = seg[n - 1, 3] + seg[n - 1, 6] * dt
    P[r, n, 4] = seg[n - 1, 4] + seg[n - 1, 7] * dt
    P[r, n, 5] = 0.0
    P[r, n, 6] = 0.0
    P[r, n, 7] = 0.0
    P[r, n, 8] = rotate
    ends[r, n] = np.inf
    for i in range(n + 1, old_len):  # (searches read ends only, and never pass the end)
        ends[r, i] = np.inf
    return speed2


@njit(cache=True)
def cut(seg, t):
    """``abm.motion.cut``: the rows of ``seg`` starting before ``t`` (at least one; the
    first row whose start is at or after ``t`` is where ``searchsorted(seg[:, T0], t,
    side="left")`` puts it), a copy, the last one ending at ``t`` if it ended later."""
    lo, hi = 0, seg.shape[0]
    while lo < hi:
        mid = (lo + hi) // 2
        if seg[mid, 0] < t:
            lo = mid + 1
        else:
            hi = mid
    n = max(lo, 1)
    out = seg[:n].copy()
    if out[n - 1, 1] > t:
        out[n - 1, 1] = t
    return out


@njit(cache=True)
def pose(P, ends, r, t, n):
    """``Swarm.pose``: robot ``r``'s position and heading at ``t`` on its plan, the ``n``
    rows of ``P[r]`` (at the plan's end when ``t`` is past it)."""
    last = n - 1
    if t >= P[r, last, 1]:
        i = last
        dt = P[r, last, 1] - P[r, last, 0]
    else:
        i = np.searchsorted(ends[r, :n], t, side="left")
        dt = t - P[r, i, 0]
    return P[r, i, 2] + P[r, i, 5] * dt, P[r, i, 3] + P[r, i, 6] * dt, P[r, i, 4] + P[r, i, 7] * dt


# ------------------------------------------------- transcendental functions (abm/motion.py)
@njit(cache=True)
def cos_sin(a):
    """``(cos(a), sin(a))`` elementwise, each the C library's value (``math.cos``)."""
    c = np.empty(len(a))
    s = np.empty(len(a))
    for i in range(len(a)):
        c[i] = math.cos(a[i])
        s[i] = math.sin(a[i])
    return c, s


@njit(cache=True)
def wrapped_cauchy(u, rho):
    """``abm.motion.wrapped_cauchy``: ``2 atan(k tan(pi (u - 1/2)))``, ``k = (1 - rho) /
    (1 + rho)``, in the order numpy evaluates that expression, with the C library's
    ``tan`` and ``atan``."""
    k = (1.0 - rho) / (1.0 + rho)
    out = np.empty(len(u))
    for i in range(len(u)):
        out[i] = 2.0 * math.atan(k * math.tan(np.pi * (u[i] - 0.5)))
    return out


@njit(cache=True, inline="always")
def _power(x, e):
    """``x ** e`` as numpy's ``array ** scalar`` gives it: its exact special cases (a
    square, a square root, a reciprocal, the value itself, one), else the C library's
    ``pow``."""
    if e == 2.0:
        return x * x
    if e == 0.5:
        return math.sqrt(x)
    if e == -1.0:
        return 1.0 / x
    if e == 1.0:
        return x
    if e == 0.0:
        return 1.0
    return math.pow(x, e)


@njit(cache=True)
def stable_variates(vv, ww, alpha):
    """The Chambers-Mallows-Stuck variates of ``abm.motion.run_durations`` (alpha < 2):
    ``sin(alpha v) / cos(v) ** (1 / alpha) * (cos((1 - alpha) v) / w) ** ((1 - alpha) /
    alpha)``, operation for operation."""
    e1 = 1.0 / alpha
    e2 = (1.0 - alpha) / alpha
    out = np.empty(len(vv))
    for i in range(len(vv)):
        v = vv[i]
        out[i] = (math.sin(alpha * v) / _power(math.cos(v), e1)
                  * _power(math.cos((1.0 - alpha) * v) / ww[i], e2))
    return out


@njit(cache=True, inline="always")
def _shared_next(buf, state, rng):
    """``streams.SharedUniforms.next``: the next uniform of the shared buffer, a block of
    the generator's uniforms drawn when it is used up (the last two blocks kept)."""
    i, filled = state[0], state[1]
    block = len(buf) // 2
    if i == filled:
        if filled == 2 * block:
            for k in range(block):
                buf[k] = buf[block + k]
            state[2] += block
            i = filled = block
        for k in range(filled, filled + block):
            buf[k] = rng.random()
        state[1] = filled + block
    state[0] = i + 1
    return buf[i]


@njit(cache=True)
def speaking_draws(buf, state, rng, step, q, p, log1m_p, n, steps, speakers, extras):
    """``Speaking``'s speaking steps drawn ahead, as ``SharedUniforms.steps(q)`` then
    ``Speaking.speakers`` draw them one step after the other, from the same buffer and
    generator (Numba's ``Generator.binomial`` and ``integers`` are numpy's algorithms on
    the same bit generator, so the draws and the stream are numpy's to the bit): for each
    step its index (``steps``), its first speaker and its second or -1 (``speakers``).
    Stops after ``len(steps)`` steps or after the first step of more than one speaker,
    whose later speakers a choice without replacement draws when there are more than one
    (``extras``: that step's later robots and their count, for the caller; else 0).
    Returns the steps drawn. Needs ``0 < p < 1``."""
    log1m_q = math.log1p(-q)
    extras[0] = extras[1] = 0
    for k in range(len(steps)):
        if q >= 1.0:
            gap = 1
        else:
            u = 1.0 - _shared_next(buf, state, rng)
            gap = max(1, int(math.ceil(math.log(u) / log1m_q)))
        step += gap
        steps[k] = step
        u = _shared_next(buf, state, rng)
        first = int(math.ceil(math.log1p(-u * q) / log1m_p)) - 1
        first = min(max(first, 0), n - 1)
        later = n - first - 1
        extra = rng.binomial(later, p) if later else 0
        speakers[k, 0] = first
        speakers[k, 1] = -1
        if extra == 1:
            speakers[k, 1] = rng.integers(0, later) + first + 1
            return k + 1
        if extra > 1:
            extras[0], extras[1] = later, extra
            return k + 1
    return len(steps)


@njit(cache=True)
def category_covers(disc, of, held, robot, x, y):
    """Whether one of ``robot``'s categories covers the point (x, y) (``Category.covers``
    of each, as ``CategoryGame.watches_entry`` asks)."""
    for j in range(held[robot]):
        c = of[robot, j]
        dx = x - disc[c, 0]
        dy = y - disc[c, 1]
        if dx * dx + dy * dy <= disc[c, 3]:
            return True
    return False


@njit(cache=True)
def category_watches(disc, of, held, robot, entries):
    """``CategoryGame.watches_entry`` of each row ``(t, x, y)`` of ``entries``, False
    where ``t`` is inf (no entry)."""
    out = np.zeros(len(entries), np.bool_)
    for q in range(len(entries)):
        if entries[q, 0] < math.inf:
            out[q] = not category_covers(disc, of, held, robot, entries[q, 1], entries[q, 2])
    return out


# what ``category_lone_steps`` stopped at (``CategoryGame.lone_steps`` goes on from there)
LONE_DONE, LONE_CONVERGED, LONE_HEAR, LONE_ROOM = 0, 1, 2, 3
_LOG_WORD_ADDED, _LOG_COLLAPSED = 4, 5  # (``abm.games.category.EVENTS``' codes)


@njit(cache=True, inline="always")
def _category_log(log_f, log_i, counts, t, disc, info, c, event):
    """One row of the categories table (``CategoryGame._log``)."""
    k = counts[5]
    log_f[k, 0] = t
    log_f[k, 1] = disc[c, 0]
    log_f[k, 2] = disc[c, 1]
    log_f[k, 3] = disc[c, 2]
    log_i[k, 0] = info[c, 0]
    log_i[k, 1] = c
    log_i[k, 2] = event
    log_i[k, 3] = info[c, 1]
    log_i[k, 4] = info[c, 2]
    counts[5] = k + 1


@njit(cache=True, inline="always")
def _ahead_next(buf, ustate):
    """``streams.AheadUniforms.next``, its blocks drawn ahead."""
    i = ustate[0]
    ustate[0] = i + 1
    return buf[i]


@njit(cache=True, inline="always")
def _category_hear(h, word, x, y, r, t, disc, info, words, of, held, holders, per_word,
                   source_words, counts, log_f, log_i, match, r0):
    """``CategoryGame.hear`` of robot ``h`` hearing ``word`` with the disc (x, y, r) when
    exactly one of its categories matches: the outcome's code (0 success, 1 failure);
    else -LONE_HEAR (none or several match: for ``hear``), or -LONE_ROOM (the category's
    words or the table are full), nothing changed."""
    found = -1
    for j in range(held[h]):
        c = of[h, j]
        dx = x - disc[c, 0]
        dy = y - disc[c, 1]
        if match == 0:
            hit = dx * dx + dy * dy <= disc[c, 3]
        else:
            reach = (r if match == 1 else r0) + disc[c, 2]
            hit = dx * dx + dy * dy < reach * reach
        if hit:
            if found >= 0:
                return -LONE_HEAR
            found = c
    if found < 0:
        return -LONE_HEAR
    c = found
    nw = info[c, 2]
    source = info[c, 1]
    at = 0
    while at < nw and words[c, at] < word:
        at += 1
    known = at < nw and words[c, at] == word
    if (counts[5] == len(log_f) or (not known and nw == words.shape[1])) and (
            not known or nw > 1):
        return -LONE_ROOM
    if known:
        if nw > 1:  # the inventory collapses onto the word (``_set_words``)
            counts[2] -= 1
            for j in range(nw):
                w = words[c, j]
                if w != word:
                    holders[w] -= 1
                    if holders[w] == 0:
                        counts[3] -= 1
                    per_word[source, w] -= 1
                    if per_word[source, w] == 0:
                        source_words[source] -= 1
            words[c, 0] = word
            info[c, 2] = 1
            _category_log(log_f, log_i, counts, t, disc, info, c, _LOG_COLLAPSED)
        return 0
    # the word joins the inventory, in order
    if nw == 1:
        counts[2] += 1
    if holders[word] == 0:
        counts[3] += 1
    holders[word] += 1
    if per_word[source, word] == 0:
        source_words[source] += 1
    per_word[source, word] += 1
    for j in range(nw, at, -1):
        words[c, j] = words[c, j - 1]
    words[c, at] = word
    info[c, 2] = nw + 1
    _category_log(log_f, log_i, counts, t, disc, info, c, _LOG_WORD_ADDED)
    return 1


@njit(cache=True)
def category_hear_each(hearers, said_words, said, t, disc, info, words, of, held,
                       holders, per_word, source_words, counts, log_f, log_i, match, r0,
                       pos, out_codes):
    """``CategoryGame.hear`` of each robot ``hearers[i]`` hearing ``said_words[i]`` with
    the disc ``said[i]``, from ``pos[0]`` on, as ``_category_hear`` plays them: the
    outcome codes; stops at a game left to ``hear`` or one needing room (its status,
    ``pos[0]`` at it), else LONE_DONE."""
    for i in range(pos[0], len(hearers)):
        code = _category_hear(hearers[i], said_words[i], said[i, 0], said[i, 1], said[i, 2],
                              t, disc, info, words, of, held, holders, per_word,
                              source_words, counts, log_f, log_i, match, r0)
        if code < 0:
            pos[0] = i
            return -code
        out_codes[i] = code
    pos[0] = len(hearers)
    return LONE_DONE


@njit(cache=True)
def category_lone_steps(times, who, receptions, state, buf, ustate, disc, info, words, of,
                        held, holders, per_word, source_words, counts, present, conv,
                        log_f, log_i, match, r0, uncommitted, pos, said, spoke, out_words,
                        out_codes):
    """``CategoryGame``'s steps of one speaker each, from step ``pos[0]`` and game
    ``pos[1]`` on (``pos[2]``: that step's message already drawn, its word ``pos[3]`` and
    its disc ``said``), each as ``message``, ``hear`` of each hearer and ``end_step``
    play it, on the game's arrays and its uniforms (``buf``, ``ustate``, as
    ``AheadUniforms``, two a step drawn ahead). Step ``j`` is heard by ``receptions[0,
    j]`` robots, the next ones of ``receptions[1]``. A game that plays on one matching
    category is played here (success, failure, a collapse); one that creates or merges
    categories is left to ``CategoryGame.hear`` (LONE_HEAR), as is a game whose category
    or table is full (LONE_ROOM), ``pos`` at that game. LONE_CONVERGED after a step at
    whose end the language converged, LONE_DONE after the last step; ``pos[0]``: the
    next step."""
    k, i, drawn = pos[0], pos[1], pos[2]
    word = pos[3]
    n_steps = len(times)
    end = 0
    for j in range(k):
        end += receptions[0, j]
    heard = receptions[1]
    while k < n_steps:
        t = times[k]
        if drawn == 0:  # ``message``
            s = who[k]
            spoke[k] = False
            n_cats = held[s]
            st = state[s]
            options = 0
            for j in range(n_cats):
                if st == uncommitted or info[of[s, j], 1] == st:
                    options += 1
            if options > 0:
                pick = 0
                if options > 1:
                    pick = min(int(_ahead_next(buf, ustate) * options), options - 1)
                c = -1
                for j in range(n_cats):
                    cj = of[s, j]
                    if st == uncommitted or info[cj, 1] == st:
                        if pick == 0:
                            c = cj
                            break
                        pick -= 1
                nw = info[c, 2]
                if nw == 1:
                    word = words[c, 0]
                else:
                    word = words[c, min(int(_ahead_next(buf, ustate) * nw), nw - 1)]
                said[0] = disc[c, 0]
                said[1] = disc[c, 1]
                said[2] = disc[c, 2]
                spoke[k] = True
            drawn = 1
        end += receptions[0, k]
        if not spoke[k]:
            i = end
        x, y, r = said[0], said[1], said[2]
        while i < end:  # ``hear``
            code = _category_hear(heard[i], word, x, y, r, t, disc, info, words, of, held,
                                  holders, per_word, source_words, counts, log_f, log_i,
                                  match, r0)
            if code < 0:
                pos[0], pos[1], pos[2], pos[3] = k, i, 1, word
                return -code
            out_codes[i] = code
            out_words[i] = word
            i += 1
        k += 1
        drawn = 0
        if counts[1] == counts[4]:  # ``end_step``: every working robot one per source
            if math.isnan(conv[0]):
                conv[0] = t
            if math.isnan(conv[1]) and counts[2] == 0:
                one = True
                for s in present:
                    if source_words[s] != 1:
                        one = False
                if one:
                    conv[1] = t
                    pos[0], pos[1], pos[2] = k, i, 0
                    return LONE_CONVERGED
    pos[0], pos[1], pos[2] = k, i, 0
    return LONE_DONE


@njit(cache=True)
def lone_games_log(times, who, receptions, positions, n_steps, state, spoke, words,
                   outcomes, r2, floats, ids, codes, size):
    """``Speaking._hear_one``'s rows of the games of steps of one speaker each (``who[k]``
    at ``times[k]``, whether it spoke ``spoke[k]``, heard by ``receptions[0, k]`` robots,
    the next ones of ``receptions[1]``; the speakers' x and y and the hearers' x and y in
    the rows of ``positions``, each game's word and outcome code), written to the games
    log's columns from row ``size[0]`` on (``GamesLog``'s layout)."""
    n = size[0]
    i = 0
    for k in range(n_steps):
        c = receptions[0, k]
        if spoke[k]:
            s = who[k]
            sx = positions[0, k]
            sy = positions[1, k]
            speaker_in_nest = sx * sx + sy * sy < r2
            for j in range(i, i + c):
                h = receptions[1, j]
                hx = positions[2, j]
                hy = positions[3, j]
                floats[0, n] = times[k]
                floats[1, n] = sx
                floats[2, n] = sy
                floats[3, n] = hx
                floats[4, n] = hy
                ids[0, n] = s
                ids[1, n] = h
                ids[2, n] = words[j]
                codes[0, n] = outcomes[j]
                codes[1, n] = state[s]
                codes[2, n] = state[h]
                codes[3, n] = speaker_in_nest
                codes[4, n] = hx * hx + hy * hy < r2
                n += 1
        i += c
    size[0] = n
