"""A recorded run as one chunk for the page (see ``encode.py``), read from the store.

What the page needs, and where it comes from:

* ``seg``: every motion segment (``segments``), sorted by robot then time: robot, t0
  (1 ms), x0, y0 (1 mm), heading0 (2 pi / 65534) and, for rotations, the turning rate
  (heading1 - heading0) / (t1 - t0) (1e-6 rad/s; a rate, not an angle, so that a live
  chunk's last rotation, cut at the chunk's end, goes on when the next chunk extends it),
  kind and commitment packed in one byte. A robot's segments are contiguous, so t1 is the
  next segment's t0 (the last one's is in ``ends``); a run whose segments are not gets a
  ``t1`` column.
* ``ev``: the language-game events in the order the game applied them: word creations
  (``words``: the creator's inventory gets the word) and played games (``games``: the
  hearer's inventory collapses to the word on success, the word is added on failure).
* ``cat``: category-game events (``categories``), each with the word it concerns, taken
  from the game or the word creation it belongs to, so that the page replays every
  category's disc and inventory.
* ``com``: commitment changes (``commitment_events``); ``con``: proximity intervals
  (``contacts``, when recorded); ``snap``: the population counts (``snapshots``), with
  the committed robots per source (``n_1`` ... ``n_K``), the sources' stocks (``s_1`` ...
  ``s_K``) and the failed robots (``n_failed``) when the run records them.

Any number of sources (docs/model.md §16): commitment states U, A ... L are codes 0 ... 12;
``meta.source_epochs`` gives every source's disc and presence over time (appearing,
moving, vanishing with ``source_events``), ``failed`` the robots that stopped for good
with the instant (``analysis.trajectories.failed_robots``).
"""

from __future__ import annotations

import math
from typing import Any

import duckdb
import numpy as np
import pandas as pd

from abm.swarm import STATE_NAMES
from analysis.trajectories import (
    failed_robots,
    failures_configured,
    run_world,
    source_epochs,
)
from analysis.view.encode import ChunkWriter

STATE_CODES = {name: k for k, name in enumerate(STATE_NAMES)}  # U 0, A 1, B 2, ..., L 12
KIND_CODES = {"straight": 0, "rotate": 1}
# ops of the ``ev`` table; hearing ops (>= 1) are drawn as speaker -> hearer lines
EV_OPS = {"created_word": 0, "success": 1, "failure": 2, "created": 3,
          "merge_success": 4, "merge_failure": 5,
          "ignored": 6}  # quorum sensing: a game that changes nothing (drawn, not applied)
CAT_EVENTS = {"created": 0, "created_heard": 1, "merged": 2, "absorbed": 3,
              "word_added": 4, "collapsed": 5,
              "dropped": 3}  # a failed robot's category leaves, as an absorbed one does
CAUSES = {"discovery": 0, "recruitment": 1, "cross_inhibition": 2, "abandonment": 3,
          "failure": 4, "depletion": 5}
HEADING_SCALE = 2 * math.pi / 65534  # radians per unit: int16 covers [-2 pi, 2 pi]
RATE_SCALE = 1e-6  # rad/s per unit of a rotation's rate
META_COLUMNS = [
    "run_id", "experiment", "seed", "status", "game", "n_robots", "area_radius",
    "source_distance", "v", "wheel_base", "body_radius", "d_comm", "tau_c", "t_max",
    "t_warmup", "t_end", "p_sigma", "p_rho", "p_s", "r0", "interaction", "visit",
    "avoidance", "locked", "record_contacts", "n_a_end", "n_b_end", "n_u_end",
    "n_words_created", "converged", "t_conv", "w_f", "w_f_source", "class",
    "t_cat_conv", "t_word_conv", "code_version", "source_capacity", "source_regrowth",
    "failure_fraction", "failure_at", "failure_rate", "snapshot_every_s",
]


class ViewError(ValueError):
    """The run cannot be shown as asked (one line, for the command line)."""


def has_table(con: duckdb.DuckDBPyConnection, name: str) -> bool:
    return bool(con.execute("SELECT count(*) FROM duckdb_tables() WHERE table_name = ?",
                            [name]).fetchone()[0])


def first_run_with_trajectories(con: duckdb.DuckDBPyConnection) -> str:
    """The first run (by id) that has recorded segments."""
    row = con.execute("SELECT min(run_id) FROM segments").fetchone() if has_table(
        con, "segments") else None
    if row is None or row[0] is None:
        raise ViewError("no run in the database has recorded trajectories "
                        "(record_trajectories: true)")
    return str(row[0])


class _Reader:
    """One run's rows, optionally those of a time window [t_from, t_to) only."""

    def __init__(self, con: duckdb.DuckDBPyConnection, run_id: str,
                 window: tuple[float, float] | None) -> None:
        self.con, self.run_id, self.window = con, run_id, window

    def df(self, sql: str, time_column: str | None = None,
           order: list[str] | None = None) -> pd.DataFrame:
        """``sql`` has one parameter, the run id; rows outside the window are dropped.

        The rows come in the order they were written (DuckDB keeps the insertion order of
        a scan), sorted by ``order`` with ties kept in that order: the order in which the
        engine logged them (an SQL ORDER BY may shuffle ties)."""
        out = self.con.execute(sql, [self.run_id]).df()
        if self.window is not None and time_column is not None:
            t = out[time_column]
            out = out[(t >= self.window[0]) & (t < self.window[1])]
        if order:
            out = out.sort_values(order, kind="stable")
        return out.reset_index(drop=True)


def _meta(run: pd.Series) -> dict[str, Any]:
    out = {}
    for key in META_COLUMNS:
        if key not in run.index:
            continue
        value = run[key]
        if value is None or (isinstance(value, float) and math.isnan(value)) or value is pd.NA:
            out[key] = None
        elif isinstance(value, np.generic):
            out[key] = value.item()
        else:
            out[key] = value
    return out


def run_chunk(con: duckdb.DuckDBPyConnection, run_id: str, compress: bool = True,
              contacts: bool = True, window: tuple[float, float] | None = None
              ) -> dict[str, Any]:
    """The recorded run ``run_id`` as one chunk (a JSON-ready dict): the whole run, or
    with ``window`` the segments and events starting in [t_from, t_to), a piece that the
    page appends to what it holds (the live mode's format, ``live.py``)."""
    r = _Reader(con, run_id, window)
    runs = r.df("SELECT * FROM runs WHERE run_id = ?")
    if runs.empty:
        raise ViewError(f"--run: no run {run_id!r} in the database")
    run = runs.iloc[0]
    seg = r.df("SELECT robot, t0, t1, x0, y0, heading0, heading1, kind, state "
               "FROM segments WHERE run_id = ?", "t0", ["robot", "t0"])
    if seg.empty and window is None:
        raise ViewError(f"run {run_id} has no recorded trajectories: rerun it with "
                        "record_trajectories: true (--set record_trajectories=true)")
    meta = _meta(run)
    world = run_world(run)  # the geometry the run used (arena_scale): the page draws it
    meta["area_radius"], meta["source_distance"] = world.area_radius, world.source_distance
    epochs = source_epochs(run)
    meta["source_epochs"] = epochs
    meta["custom_sources"] = _field_set(run, "sources") or _field_set(run, "source_events")
    n = int(run.n_robots)
    w = ChunkWriter(compress=compress)
    ends = _segments(w, seg, n)
    words = _words(r)
    _events(w, r, words)
    if run.game == "category":
        _categories(w, r, words)
    _commitments(w, r)
    if contacts and has_table(con, "contacts"):
        _contacts(w, r)
    _snapshots(w, r, len(epochs[0]["sources"]))
    word_list = [[int(r.word), r.source, int(r.creator), float(r.t_created)]
                 for r in words.itertuples()]
    failed = ([[robot, t] for robot, t in sorted(failed_robots(seg).items())]
              if failures_configured(run) else [])
    return w.finish(meta=meta, ends=ends, words=word_list, failed=failed)


def _field_set(run: pd.Series, name: str) -> bool:
    value = run.get(name)
    return value is not None and value is not pd.NA and not (
        isinstance(value, float) and math.isnan(value))


def _segments(w: ChunkWriter, seg: pd.DataFrame, n: int) -> list[float | None]:
    robot = seg.robot.to_numpy()
    t0, t1 = seg.t0.to_numpy(), seg.t1.to_numpy()
    same = robot[1:] == robot[:-1]
    contiguous = bool(np.all(np.abs(t0[1:][same] - t1[:-1][same]) < 5e-4))
    h0 = np.mod(seg.heading0.to_numpy() + math.pi, 2 * math.pi) - math.pi
    rotate = (seg.kind == "rotate").to_numpy()
    span = t1 - t0
    rate = np.where(rotate & (span > 0), (seg.heading1.to_numpy() - seg.heading0.to_numpy())
                    / np.where(span > 0, span, 1.0), 0.0)
    ks = (seg.kind.map(KIND_CODES).to_numpy() | (seg.state.map(STATE_CODES).to_numpy() << 1))
    w.table("seg", len(seg))
    w.column("seg", "robot", robot)
    w.column("seg", "t0", t0, scale=1e-3, delta=True)
    if not contiguous:
        w.column("seg", "t1", t1, scale=1e-3, delta=True)
    w.column("seg", "x0", seg.x0, scale=1e-3, delta=True)
    w.column("seg", "y0", seg.y0, scale=1e-3, delta=True)
    w.column("seg", "h0", h0, scale=HEADING_SCALE)
    w.column("seg", "rate", rate, scale=RATE_SCALE)
    w.column("seg", "ks", ks)
    last = seg.groupby("robot").t1.max()
    return [float(last[r]) if r in last.index else None for r in range(n)]


def _words(r: _Reader) -> pd.DataFrame:
    return r.df("SELECT word, t_created, creator, source FROM words WHERE run_id = ?",
                "t_created", ["t_created", "word"])


def _events(w: ChunkWriter, r: _Reader, words: pd.DataFrame) -> None:
    """Word creations and games, merged in the game's order: at equal times a creation
    (made when the speaker or entrant acts) comes before the games of that instant."""
    games = r.df("SELECT t, speaker, hearer, word, outcome FROM games WHERE run_id = ?",
                 "t", ["t"])
    created = pd.DataFrame({"t": words.t_created, "speaker": -1, "hearer": words.creator,
                            "word": words.word, "op": EV_OPS["created_word"], "order": 0})
    played = pd.DataFrame({"t": games.t, "speaker": games.speaker, "hearer": games.hearer,
                           "word": games.word, "op": games.outcome.map(EV_OPS).fillna(1),
                           "order": 1})
    ev = pd.concat([created, played], ignore_index=True).sort_values(
        ["t", "order"], kind="stable")
    w.table("ev", len(ev))
    w.column("ev", "t", ev.t, scale=1e-3, delta=True)
    w.column("ev", "a", ev.speaker)
    w.column("ev", "b", ev.hearer)
    w.column("ev", "w", ev.word)
    w.column("ev", "op", ev.op)


def _categories(w: ChunkWriter, r: _Reader, words: pd.DataFrame) -> None:
    """Category events with their word: a creation on source entry carries the word
    created with it; a heard creation, an added word or a collapse the game's word."""
    # the rows in the order the game logged them
    cats = r.df("SELECT t, robot, category, event, x, y, radius, source "
                "FROM categories WHERE run_id = ?", "t")
    cats = cats.reset_index(names="seq")
    games = r.df("SELECT t, hearer AS robot, word AS game_word FROM games WHERE run_id = ?",
                 "t")
    made = words.rename(columns={"t_created": "t", "creator": "robot", "word": "new_word"})
    cats = cats.merge(games.drop_duplicates(["t", "robot"]), on=["t", "robot"], how="left")
    cats = cats.merge(made[["t", "robot", "new_word"]].drop_duplicates(["t", "robot"]),
                      on=["t", "robot"], how="left").sort_values("seq")
    word = np.where(cats.event == "created", cats.new_word,
                    np.where(cats.event.isin(["created_heard", "word_added", "collapsed"]),
                             cats.game_word, np.nan)).astype(float)
    w.table("cat", len(cats))
    w.column("cat", "t", cats.t, scale=1e-3, delta=True)
    w.column("cat", "robot", cats.robot)
    w.column("cat", "id", cats.category)
    w.column("cat", "event", cats.event.map(CAT_EVENTS))
    w.column("cat", "x", cats.x, scale=1e-3)
    w.column("cat", "y", cats.y, scale=1e-3)
    w.column("cat", "r", cats.radius, scale=1e-3)
    w.column("cat", "src", cats.source.map(STATE_CODES))
    w.column("cat", "w", word, null=-1)


def _commitments(w: ChunkWriter, r: _Reader) -> None:
    com = r.df("SELECT t, robot, new_state, cause FROM commitment_events WHERE run_id = ?",
               "t", ["t"])
    w.table("com", len(com))
    w.column("com", "t", com.t, scale=1e-3, delta=True)
    w.column("com", "robot", com.robot)
    w.column("com", "state", com.new_state.map(STATE_CODES))
    w.column("com", "cause", com.cause.map(CAUSES).fillna(0))


def _contacts(w: ChunkWriter, r: _Reader) -> None:
    c = r.df("SELECT robot_i, robot_j, t_start, t_end FROM contacts WHERE run_id = ?",
             "t_start", ["t_start", "robot_i", "robot_j"])  # (the table has no row order)
    if c.empty:
        return
    start = np.rint(c.t_start.to_numpy() * 1e3)
    w.table("con", len(c))
    w.column("con", "ts", start * 1e-3, scale=1e-3, delta=True)
    w.column("con", "dur", np.rint(c.t_end.to_numpy() * 1e3) * 1e-3 - start * 1e-3,
             scale=1e-3)
    w.column("con", "i", c.robot_i)
    w.column("con", "j", c.robot_j)


def _snapshots(w: ChunkWriter, r: _Reader, k: int) -> None:
    """The counts; with K sources (or sources that change) the committed robots per
    source ``n_1`` ... ``n_K``, with depletion the stocks ``s_1`` ... ``s_K``, with
    failures ``n_failed``: columns present when the run records them."""
    have = set(r.con.execute("SELECT column_name FROM duckdb_columns() "
                             "WHERE table_name = 'snapshots'").df().column_name)
    extra = [c for c in ("n_by_source", "stock_by_source", "n_failed") if c in have]
    s = r.df("SELECT t, n_a, n_b, n_u, n_words, n_categories_mean"
             + "".join(f", {c}" for c in extra)
             + " FROM snapshots WHERE run_id = ?", "t", ["t"])
    w.table("snap", len(s))
    w.column("snap", "t", s.t, scale=1e-3, delta=True)
    for name in ("n_a", "n_b", "n_u", "n_words"):
        w.column("snap", name, s[name].astype(float), null=-1)
    w.column("snap", "n_cat", s.n_categories_mean.astype(float), scale=1e-3, null=-1)
    for column, prefix, scale in (("n_by_source", "n_", 1.0), ("stock_by_source", "s_", 1e-3)):
        if column not in extra or not s[column].notna().any():
            continue
        values = np.full((len(s), k), np.nan)
        for i, row in enumerate(s[column]):
            if row is not None and not (isinstance(row, float) and math.isnan(row)):
                row = np.asarray(row, dtype=float)[:k]
                values[i, :len(row)] = row
        values[~np.isfinite(values)] = np.nan  # an unlimited stock: no level to show
        for j in range(k):
            w.column("snap", f"{prefix}{j + 1}", values[:, j], scale=scale, null=-1)
    if "n_failed" in extra and s.n_failed.notna().any():
        w.column("snap", "n_failed", s.n_failed.astype(float), null=-1)
