"""An animation of one recorded run: ``abm render DB --run RUN_ID --out run.gif``.

Drawn from the store alone: positions from the ``segments`` table (exact, closed form),
commitments from its ``state`` column, and each robot's words replayed from the ``words``
and ``games`` tables (a success collapses the hearer's inventory to the word, a failure
adds it), or for the category game its number of categories from the ``categories``
events. The arena is to scale.

Any number of sources (docs/model.md §16): every source is drawn where it is at each
frame (appearing, moving, vanishing with ``source_events``), robots take their source's
colour (``SOURCE_COLOURS``, the page's palette), the stocks are written under the
sources when they deplete, and failed robots are drawn hollow and crossed.
"""

from __future__ import annotations

import math
import shutil
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
from matplotlib import animation  # noqa: E402
from matplotlib.patches import Circle  # noqa: E402

from abm.motion import SOURCE_NAMES  # noqa: E402
from abm.store import Store  # noqa: E402
from analysis.trajectories import (  # noqa: E402
    failed_robots,
    failures_configured,
    run_world,
    source_epochs,
)

# one colour per source A..L, none of them the uncommitted grey (as in the page)
SOURCE_COLOURS = ["#1b9e77", "#d95f02", "#7570b3", "#e7298a", "#66a61e", "#e6ab02",
                  "#a6761d", "#1f78b4", "#e31a1c", "#6a3d9a", "#17becf", "#fb9a99"]
STATE_COLOURS = {"U": "#8c8c8c", **dict(zip(SOURCE_NAMES, SOURCE_COLOURS, strict=True))}
MAX_FRAMES = 20_000
MAX_FPS = 100


class RenderError(ValueError):
    """The run cannot be rendered as asked (one line, for the command line)."""


def check_frames(start: float | None, end: float | None, every: float, fps: int) -> None:
    """The frame arguments, before anything is read: finite times, a positive period, a
    frame rate in [1, MAX_FPS]."""
    for name, value in (("--start", start), ("--end", end)):
        if value is not None and not math.isfinite(value):
            raise RenderError(f"{name}: expected a finite time in seconds, got {value:g}")
    if not (math.isfinite(every) and every > 0):
        raise RenderError(f"--every: expected simulated seconds per frame > 0, got {every:g}")
    if not 1 <= fps <= MAX_FPS:
        raise RenderError(f"--fps: expected an integer in [1, {MAX_FPS}], got {fps}")


def frame_times(run: pd.Series, start: float | None, end: float | None,
                every: float) -> np.ndarray:
    start = float(run.t_warmup) if start is None else start
    end = min(float(run.t_end), start + 1500.0) if end is None else min(end, float(run.t_end))
    if end <= start:
        raise RenderError(f"--start/--end: empty window [{start:g}, {end:g}] "
                          f"(the run lasts {float(run.t_end):g} s)")
    frames = math.floor((end - start) / every) + 1
    if frames > MAX_FRAMES:
        least = (end - start) / (MAX_FRAMES - 1)
        raise RenderError(f"--every: {frames} frames over [{start:g}, {end:g}] s, at most "
                          f"{MAX_FRAMES}: expected --every >= {least:.3g}")
    return np.arange(start, end + 1e-9, every)


def robot_positions(segments: pd.DataFrame, n_robots: int, times: np.ndarray):
    """Positions (n, frames) and states (n, frames) of every robot at the frame times."""
    xs = np.zeros((n_robots, len(times)))
    ys = np.zeros_like(xs)
    states = np.empty((n_robots, len(times)), dtype=object)
    for robot, g in segments.groupby("robot"):
        g = g.sort_values("t0")
        i = np.minimum(np.searchsorted(g.t1.to_numpy(), times, side="left"), len(g) - 1)
        t0, t1 = g.t0.to_numpy()[i], g.t1.to_numpy()[i]
        frac = np.clip((times - t0) / np.where(t1 > t0, t1 - t0, 1.0), 0.0, 1.0)
        xs[robot] = g.x0.to_numpy()[i] + (g.x1.to_numpy()[i] - g.x0.to_numpy()[i]) * frac
        ys[robot] = g.y0.to_numpy()[i] + (g.y1.to_numpy()[i] - g.y0.to_numpy()[i]) * frac
        states[robot] = g.state.to_numpy()[i]
    return xs, ys, states


def word_labels(store: Store, run_id: str, n_robots: int, times: np.ndarray,
                failed: dict[int, float] | None = None) -> np.ndarray:
    """Each robot's words at each frame time, as short labels ('' when it has none).

    Replays the naming game from the logs: a word enters its creator's inventory when
    created; a game's hearer collapses to the word on success and adds it on failure.
    A robot of ``failed`` (robot -> instant, ``analysis.trajectories.failed_robots``)
    leaves the game then, after the games of that instant: its inventory is emptied.
    """
    created = store.query("SELECT t_created AS t, creator AS robot, word FROM words "
                          "WHERE run_id = ?", [run_id])
    games = store.query("SELECT t, hearer AS robot, word, outcome FROM games WHERE run_id = ?",
                        [run_id])
    failures = pd.DataFrame({"t": list((failed or {}).values()),
                             "robot": list((failed or {}).keys()), "word": -1,
                             "outcome": "dropped", "order": 2})
    events = pd.concat([created.assign(outcome="failure", order=0),
                        games.assign(order=1), failures], ignore_index=True)
    events = events.sort_values(["t", "order"], kind="stable")
    inventories: list[set[int]] = [set() for _ in range(n_robots)]
    labels = np.empty((n_robots, len(times)), dtype=object)
    rows = events[["t", "robot", "word", "outcome"]].itertuples(index=False)
    pending = next(rows, None)
    for k, t in enumerate(times):
        while pending is not None and pending.t <= t:
            inv = inventories[int(pending.robot)]
            if pending.outcome in ("success", "dropped"):
                inv.clear()
            if pending.outcome not in ("dropped", "ignored"):  # (ignored: quorum sensing)
                inv.add(int(pending.word))
            pending = next(rows, None)
        for r, inv in enumerate(inventories):
            labels[r, k] = "" if not inv else (
                str(min(inv)) if len(inv) == 1 else f"{min(inv)}+{len(inv) - 1}")
    return labels


def category_labels(store: Store, run_id: str, n_robots: int, times: np.ndarray,
                    failed: dict[int, float] | None = None) -> np.ndarray:
    """Each robot's number of categories at each frame time ('3c'), from the events; a
    robot of ``failed`` has none from its failure on."""
    events = store.query("SELECT t, robot, event FROM categories WHERE run_id = ? ORDER BY t",
                         [run_id])
    delta = events.event.map({"created": 1, "created_heard": 1, "absorbed": -1}).fillna(0)
    counts = np.zeros((n_robots, len(times)), dtype=int)
    for robot, g in events.assign(delta=delta).groupby("robot"):
        cumulative = np.cumsum(g.delta.to_numpy())
        k = np.searchsorted(g.t.to_numpy(), times, side="right")
        counts[robot] = np.where(k > 0, cumulative[np.maximum(k - 1, 0)], 0)
    for robot, t in (failed or {}).items():
        counts[robot, times >= t] = 0
    return np.where(counts > 0, np.char.add(counts.astype(str), "c"), "").astype(object)


def render(store: Store, run_id: str, out: Path, start: float | None = None,
           end: float | None = None, every: float = 5.0, fps: int = 20,
           show_range: bool = False) -> Path:
    """Write an animation (GIF, or MP4 where ffmpeg exists) of one run."""
    runs = store.query("SELECT * FROM runs WHERE run_id = ?", [run_id])
    if runs.empty:
        raise RenderError(f"--run: no run {run_id!r} in the database")
    run = runs.iloc[0]
    segments = store.query("SELECT robot, t0, t1, x0, y0, x1, y1, heading0, heading1, kind, "
                           "state FROM segments WHERE run_id = ?", [run_id])
    if segments.empty:
        raise RenderError(f"--run: run {run_id} has no recorded trajectories "
                          "(rerun it with record_trajectories: true)")
    if out.suffix.lower() == ".mp4" and shutil.which("ffmpeg") is None:
        raise RenderError("--out: .mp4 needs ffmpeg, which this machine lacks; use .gif")
    if out.suffix.lower() not in (".gif", ".mp4"):
        raise RenderError(f"--out: expected a .gif or .mp4 file, got {out.name!r}")
    n = int(run.n_robots)
    times = frame_times(run, start, end, every)
    xs, ys, states = robot_positions(segments, n, times)
    failed = failed_robots(segments) if failures_configured(run) else {}
    if run.game_kind == "naming":
        labels = word_labels(store, run_id, n, times, failed)
    elif run.game_kind == "category":
        labels = category_labels(store, run_id, n, times, failed)
    else:
        labels = np.full((n, len(times)), "", dtype=object)
    fail_t = np.array([failed.get(r, np.inf) for r in range(n)])
    stocks = _stocks(store, run_id, times)
    fig = _animate(run, times, xs, ys, states, labels, show_range, fail_t, stocks)
    writer = (animation.FFMpegWriter(fps=fps) if out.suffix.lower() == ".mp4"
              else animation.PillowWriter(fps=fps))
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.anim.save(str(out), writer=writer, dpi=90)
    plt.close(fig)
    return out


def _stocks(store: Store, run_id: str, times: np.ndarray) -> np.ndarray | None:
    """The sources' stocks (frames, K) at the frame times, from the last snapshot at or
    before each (None when the run's sources do not deplete)."""
    have = set(store.query("SELECT column_name FROM duckdb_columns() "
                           "WHERE table_name = 'snapshots'").column_name)
    if "stock_by_source" not in have:
        return None
    snap = store.query("SELECT t, stock_by_source FROM snapshots WHERE run_id = ? "
                       "AND stock_by_source IS NOT NULL ORDER BY t", [run_id])
    if snap.empty:
        return None
    levels = np.array([np.asarray(v, dtype=float) for v in snap.stock_by_source])
    k = np.searchsorted(snap.t.to_numpy(), times, side="right") - 1
    out = levels[np.maximum(k, 0)]
    out[k < 0] = np.nan
    return out


def _arena_limits(run, epochs: list[dict]) -> tuple[float, float, float, float]:
    """x and y limits: the paper's frame for its two sources, else every source's disc at
    any time of the run and the nest, with a margin."""
    world = run_world(run)
    radius, distance = world.area_radius, world.source_distance
    if len(epochs) == 1 and len(epochs[0]["sources"]) == 2 and all(
            s[1] == 0.0 and abs(s[0]) == distance for s in epochs[0]["sources"]):
        span = distance + radius + 0.9  # the three areas, to scale
        return -span, span, -0.45 * span, 0.45 * span
    discs = [(0.0, 0.0, radius)] + [tuple(s[:3]) for e in epochs for s in e["sources"]]
    x0 = min(x - r for x, _, r in discs) - 0.6
    x1 = max(x + r for x, _, r in discs) + 0.6
    y0 = min(y - r for _, y, r in discs) - 0.6
    y1 = max(y + r for _, y, r in discs) + 0.6
    return x0, x1, y0, y1


def _animate(run, times, xs, ys, states, labels, show_range: bool,
             fail_t: np.ndarray | None = None, stocks: np.ndarray | None = None):
    radius, d_comm = run_world(run).area_radius, float(run.d_comm)
    epochs = source_epochs(run)
    x0, x1, y0, y1 = _arena_limits(run, epochs)
    height = min(7.5, max(4.4, 9 * (y1 - y0) / (x1 - x0)))
    fig, ax = plt.subplots(figsize=(9, height))
    ax.add_patch(Circle((0.0, 0.0), radius, facecolor="#333333", alpha=0.15,
                        edgecolor="#333333"))
    ax.text(0.0, -radius - 0.12, "nest", ha="center", va="top", fontsize=9)
    discs, names = [], []
    for k, (x, y, r, present) in enumerate(epochs[0]["sources"]):
        colour = SOURCE_COLOURS[k]
        disc = Circle((x, y), r, facecolor=colour, alpha=0.15, edgecolor=colour,
                      visible=present)
        ax.add_patch(disc)
        discs.append(disc)
        names.append(ax.text(x, y - r - 0.12, SOURCE_NAMES[k], ha="center", va="top",
                             fontsize=9, visible=present))
    epoch_at = np.searchsorted([e["t"] for e in epochs], times, side="right") - 1
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    ax.set_aspect("equal")
    ax.grid(False)  # (whatever style figures drawn before in this process set)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    n = len(xs)
    fail_t = np.full(n, np.inf) if fail_t is None else fail_t

    def colours(k):
        return [STATE_COLOURS[s] for s in states[:, k]]

    dots = ax.scatter(xs[:, 0], ys[:, 0], s=22, zorder=3, c=colours(0))
    # failed robots: hollow, crossed (drawn over their dot, which is hidden)
    hollow = ax.scatter([], [], s=22, zorder=3, facecolors="white", edgecolors="#333333",
                        linewidths=0.9)
    crosses = ax.scatter([], [], s=22, zorder=4, marker="x", c="#333333", linewidths=0.9)
    ranges = [Circle((0, 0), d_comm, fill=False, lw=0.4, alpha=0.4, zorder=2)
              for _ in range(len(xs))] if show_range else []
    for ring in ranges:
        ax.add_patch(ring)
    texts = [ax.text(0, 0, "", fontsize=6, zorder=4) for _ in range(len(xs))]
    clock = ax.text(0.01, 0.98, "", transform=ax.transAxes, va="top", fontsize=9)
    title = (f"run {run.run_id} ({run.experiment}, game {run.game}, P_sigma={run.p_sigma:g})"
             "  (explorers beyond the frame are not shown)")
    ax.set_title(title, fontsize=9)

    def update(k):
        failed = fail_t <= times[k]
        xy = np.column_stack((xs[:, k], ys[:, k]))
        dots.set_offsets(xy)
        dots.set_color([c if not f else (0, 0, 0, 0) for c, f in
                        zip(colours(k), failed, strict=True)])
        hollow.set_offsets(xy[failed] if failed.any() else np.empty((0, 2)))
        crosses.set_offsets(xy[failed] if failed.any() else np.empty((0, 2)))
        for j, (x, y, r, present) in enumerate(epochs[epoch_at[k]]["sources"]):
            discs[j].set_visible(present)
            discs[j].center = (x, y)
            discs[j].set_radius(r)
            names[j].set_visible(present)
            names[j].set_position((x, y - r - 0.12))
            level = "" if stocks is None or np.isnan(stocks[k, j]) else \
                f" \u00b7 {int(stocks[k, j])}"
            names[j].set_text(SOURCE_NAMES[j] + level)
        for r, text in enumerate(texts):
            text.set_position((xs[r, k] + 0.03, ys[r, k] + 0.03))
            text.set_text(labels[r, k])
        for r, ring in enumerate(ranges):
            ring.center = (xs[r, k], ys[r, k])
        working = states[~failed, k]
        counts = {s: int((working == s).sum()) for s in ("U", *SOURCE_NAMES[:len(discs)])}
        text = f"t = {times[k]:.0f} s   " + "  ".join(
            f"|P_{s}| = {counts[s]}" for s in SOURCE_NAMES[:len(discs)]) + \
            f"  |P_U| = {counts['U']}"
        if failed.any() or np.isfinite(fail_t).any():
            text += f"  failed {int(failed.sum())}"
        clock.set_text(text)
        return [dots, hollow, crosses, clock, *discs, *names, *texts, *ranges]

    fig.anim = animation.FuncAnimation(fig, update, frames=len(times), blit=False)
    fig.tight_layout()
    return fig
