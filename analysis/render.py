"""An animation of one recorded run: ``abm render DB --run RUN_ID --out run.gif``.

Drawn from the store alone: positions from the ``segments`` table (exact, closed form),
commitments from its ``state`` column, and each robot's words replayed from the ``words``
and ``games`` tables (a success collapses the hearer's inventory to the word, a failure
adds it), or for the category game its number of categories from the ``categories``
events. The arena is to scale.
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

from abm.store import Store  # noqa: E402

STATE_COLOURS = {"U": "#8c8c8c", "A": "#1b9e77", "B": "#d95f02"}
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


def word_labels(store: Store, run_id: str, n_robots: int, times: np.ndarray) -> np.ndarray:
    """Each robot's words at each frame time, as short labels ('' when it has none).

    Replays the naming game from the logs: a word enters its creator's inventory when
    created; a game's hearer collapses to the word on success and adds it on failure.
    """
    created = store.query("SELECT t_created AS t, creator AS robot, word FROM words "
                          "WHERE run_id = ?", [run_id])
    games = store.query("SELECT t, hearer AS robot, word, outcome FROM games WHERE run_id = ?",
                        [run_id])
    events = pd.concat([created.assign(outcome="failure", order=0),
                        games.assign(order=1)], ignore_index=True)
    events = events.sort_values(["t", "order"], kind="stable")
    inventories: list[set[int]] = [set() for _ in range(n_robots)]
    labels = np.empty((n_robots, len(times)), dtype=object)
    rows = events[["t", "robot", "word", "outcome"]].itertuples(index=False)
    pending = next(rows, None)
    for k, t in enumerate(times):
        while pending is not None and pending.t <= t:
            inv = inventories[int(pending.robot)]
            if pending.outcome == "success":
                inv.clear()
            if pending.outcome != "ignored":  # (quorum sensing: an ignored word changes nothing)
                inv.add(int(pending.word))
            pending = next(rows, None)
        for r, inv in enumerate(inventories):
            labels[r, k] = "" if not inv else (
                str(min(inv)) if len(inv) == 1 else f"{min(inv)}+{len(inv) - 1}")
    return labels


def category_labels(store: Store, run_id: str, n_robots: int, times: np.ndarray) -> np.ndarray:
    """Each robot's number of categories at each frame time ('3c'), from the events."""
    events = store.query("SELECT t, robot, event FROM categories WHERE run_id = ? ORDER BY t",
                         [run_id])
    delta = events.event.map({"created": 1, "created_heard": 1, "absorbed": -1}).fillna(0)
    counts = np.zeros((n_robots, len(times)), dtype=int)
    for robot, g in events.assign(delta=delta).groupby("robot"):
        cumulative = np.cumsum(g.delta.to_numpy())
        k = np.searchsorted(g.t.to_numpy(), times, side="right")
        counts[robot] = np.where(k > 0, cumulative[np.maximum(k - 1, 0)], 0)
    return np.where(counts > 0, np.char.add(counts.astype(str), "c"), "").astype(object)


def render(store: Store, run_id: str, out: Path, start: float | None = None,
           end: float | None = None, every: float = 5.0, fps: int = 20,
           show_range: bool = False) -> Path:
    """Write an animation (GIF, or MP4 where ffmpeg exists) of one run."""
    runs = store.query("SELECT * FROM runs WHERE run_id = ?", [run_id])
    if runs.empty:
        raise RenderError(f"--run: no run {run_id!r} in the database")
    run = runs.iloc[0]
    segments = store.query("SELECT robot, t0, t1, x0, y0, x1, y1, state FROM segments "
                           "WHERE run_id = ?", [run_id])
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
    if run.game_kind == "naming":
        labels = word_labels(store, run_id, n, times)
    elif run.game_kind == "category":
        labels = category_labels(store, run_id, n, times)
    else:
        labels = np.full((n, len(times)), "", dtype=object)
    fig = _animate(run, times, xs, ys, states, labels, show_range)
    writer = (animation.FFMpegWriter(fps=fps) if out.suffix.lower() == ".mp4"
              else animation.PillowWriter(fps=fps))
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.anim.save(str(out), writer=writer, dpi=90)
    plt.close(fig)
    return out


def _animate(run, times, xs, ys, states, labels, show_range: bool):
    d, radius, d_comm = float(run.source_distance), float(run.area_radius), float(run.d_comm)
    fig, ax = plt.subplots(figsize=(9, 4.4))
    for cx, name in ((-d, "A"), (0.0, "nest"), (d, "B")):
        colour = STATE_COLOURS.get(name, "#333333")
        ax.add_patch(Circle((cx, 0.0), radius, facecolor=colour, alpha=0.15,
                            edgecolor=colour))
        ax.text(cx, -radius - 0.12, name, ha="center", va="top", fontsize=9)
    span = d + radius + 0.9  # the three areas and their surroundings, to scale
    ax.set_xlim(-span, span)
    ax.set_ylim(-0.45 * span, 0.45 * span)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    dots = ax.scatter(xs[:, 0], ys[:, 0], s=22, zorder=3,
                      c=[STATE_COLOURS[s] for s in states[:, 0]])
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
        dots.set_offsets(np.column_stack((xs[:, k], ys[:, k])))
        dots.set_color([STATE_COLOURS[s] for s in states[:, k]])
        for r, text in enumerate(texts):
            text.set_position((xs[r, k] + 0.03, ys[r, k] + 0.03))
            text.set_text(labels[r, k])
        for r, ring in enumerate(ranges):
            ring.center = (xs[r, k], ys[r, k])
        counts = {s: int((states[:, k] == s).sum()) for s in "UAB"}
        clock.set_text(f"t = {times[k]:.0f} s   |P_A| = {counts['A']}  |P_B| = {counts['B']}"
                       f"  |P_U| = {counts['U']}")
        return [dots, clock, *texts, *ranges]

    fig.anim = animation.FuncAnimation(fig, update, frames=len(times), blit=False)
    fig.tight_layout()
    return fig
