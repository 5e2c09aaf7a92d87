"""The observables of docs/model.md §6 in the snapshots table, recomputed from first
principles (inventories replayed from words and games, commitments from their events),
and sql/observables.sql against a pandas computation."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from abm.store import Store, read_sql_file

COLUMNS = ["n_words", "n_words_a", "n_words_b", "n_pwa", "n_pwb", "n_pw0", "n_pm", "n_ps",
           "polarised", "matching", "complete"]


def observables(store: Store, run_id: str, times: list[float]) -> pd.DataFrame:
    """§6 at each time, from the logs alone: a word enters its creator's inventory when it
    is created; a game's hearer collapses its inventory to the word on success and adds
    the word on failure; commitments follow commitment_events."""
    n = int(store.query("SELECT n_robots FROM runs WHERE run_id = ?", [run_id]).n_robots[0])
    words = store.query("SELECT word, t_created AS t, creator AS robot, source FROM words "
                        "WHERE run_id = ?", [run_id])
    games = store.query("SELECT t, hearer AS robot, word, outcome FROM games WHERE run_id = ?",
                        [run_id])
    commits = store.query("SELECT t, robot, new_state FROM commitment_events WHERE run_id = ? "
                          "ORDER BY t", [run_id])
    source = dict(zip(words.word, words.source, strict=True))
    events = pd.concat([words.assign(outcome="failure", order=0)[["t", "robot", "word",
                                                                  "outcome", "order"]],
                        games.assign(order=1)], ignore_index=True)
    events = events.sort_values(["t", "order"], kind="stable")
    inventory: list[set[int]] = [set() for _ in range(n)]
    state = np.array(["U"] * n, dtype=object)
    ev = iter(events[["t", "robot", "word", "outcome"]].itertuples(index=False))
    cm = iter(commits.itertuples(index=False))
    e, c = next(ev, None), next(cm, None)
    rows = []
    for t in times:
        while e is not None and e.t <= t:
            inv = inventory[int(e.robot)]
            if e.outcome == "success":
                inv.clear()
            inv.add(int(e.word))
            e = next(ev, None)
        while c is not None and c.t <= t:
            state[int(c.robot)] = c.new_state
            c = next(cm, None)
        present = set().union(*inventory)
        w_a = sum(source[w] == "A" for w in present)
        w_b = len(present) - w_a
        has_a = np.array([any(source[w] == "A" for w in inv) for inv in inventory])
        has_b = np.array([any(source[w] == "B" for w in inv) for inv in inventory])
        in_a, in_b = state == "A", state == "B"
        n_ps = int(((in_a & has_b) | (in_b & has_a)).sum())
        if in_a.sum() == in_b.sum():
            matching = complete = None
        else:
            w_o, w_x = (w_a, w_b) if in_a.sum() > in_b.sum() else (w_b, w_a)
            matching, complete = (w_x == 0 and w_o > 0), (w_o == 1 and w_x == 1)
        rows.append({"t": t, "n_words": len(present), "n_words_a": w_a, "n_words_b": w_b,
                     "n_pwa": int(has_a.sum()), "n_pwb": int(has_b.sum()),
                     "n_pw0": sum(not inv for inv in inventory),
                     "n_pm": int(((has_a & in_a) | (has_b & in_b)).sum()), "n_ps": n_ps,
                     "polarised": n_ps == 0, "matching": matching, "complete": complete})
    return pd.DataFrame(rows)


@pytest.mark.parametrize("game", ["classic", "spatial"])
def test_snapshot_observables_equal_a_replay_of_the_logs(small_paper_db, game):
    with Store(small_paper_db, read_only=True) as store:
        runs = store.query("SELECT run_id FROM runs WHERE game = ? ORDER BY p_sigma, p_s, seed",
                           [game]).run_id
        checked = 0
        for run_id in runs[:3]:
            snaps = store.query("SELECT * FROM snapshots WHERE run_id = ? ORDER BY t", [run_id])
            instants = np.concatenate([
                store.query(f"SELECT t FROM {table} WHERE run_id = ?", [run_id]).t.to_numpy()
                for table in ("games", "commitment_events")]
                + [store.query("SELECT t_created AS t FROM words WHERE run_id = ?",
                               [run_id]).t.to_numpy()])
            # snapshots at an instant with no event (an event at the very instant may be
            # logged before or after the snapshot)
            clear = snaps[[np.abs(instants - t).min() > 1e-6 for t in snaps.t]]
            pick = clear.iloc[np.linspace(0, len(clear) - 1, 12).astype(int)]
            mine = observables(store, run_id, list(pick.t))
            stored = pick[["t", *COLUMNS]].reset_index(drop=True)
            assert stored.n_words.max() > 1  # the picked times see the game under way
            for column in COLUMNS:
                a = [None if pd.isna(v) else v for v in stored[column]]
                b = [None if v is None or (isinstance(v, float) and np.isnan(v)) else v
                     for v in mine[column]]
                assert a == b, (run_id, column)
            checked += len(pick)
    assert checked >= 30


def test_observables_query_equals_pandas(small_paper_db):
    step = 500.0
    with Store(small_paper_db, read_only=True) as store:
        got = store.query(read_sql_file("observables.sql"), {"step": step})
        runs = store.query("SELECT run_id, game, p_sigma, p_s, t_max FROM runs "
                           "WHERE game_kind = 'naming'")
        snaps = store.query("SELECT s.* FROM snapshots s JOIN runs r USING (run_id) "
                            "WHERE r.game_kind = 'naming' ORDER BY run_id, t")
    rows = []
    for run in runs.itertuples():
        s = snaps[snaps.run_id == run.run_id]
        grid = np.arange(0.0, run.t_max + 1, step)
        last = s.iloc[np.searchsorted(s.t.to_numpy(), grid, side="right") - 1]
        rows.append(last.assign(t=grid, game=run.game, p_sigma=run.p_sigma, p_s=run.p_s))
    every = pd.concat(rows, ignore_index=True)
    every["matching"] = every.matching.astype("float")
    every["complete"] = every.complete.astype("float")
    want = every.groupby(["game", "p_sigma", "p_s", "t"]).agg(
        runs=("run_id", "size"), mean_pm=("n_pm", "mean"), mean_ps=("n_ps", "mean"),
        share_polarised=("polarised", "mean"), defined=("matching", "count"),
        share_matching=("matching", "mean"), share_complete=("complete", "mean")
    ).reset_index()
    assert len(got) == len(want) > 0
    got = got.sort_values(["game", "p_sigma", "p_s", "t"]).reset_index(drop=True)
    for column in ["runs", "defined"]:
        assert (got[column].to_numpy() == want[column].to_numpy()).all(), column
    for column in ["mean_pm", "mean_ps", "share_polarised", "share_matching", "share_complete"]:
        np.testing.assert_allclose(got[column].astype(float), want[column].astype(float),
                                   rtol=1e-12, equal_nan=True, err_msg=column)
    # the observables move: some runs reach a matching vocabulary
    assert got.share_matching.max() > 0


@pytest.mark.parametrize("scale", ["none", "density"])
def test_snapshot_occupancy_counts_the_recorded_segments(scale):
    """n_in_nest and n_in_sources equal, at every snapshot, the robots whose recorded
    segment at that instant lies in the nest or in a source (segments are cut at every
    area crossing, so a segment's area holds throughout): an independent count."""
    from abm.config import default_config
    from abm.simulation import run

    n = 50 if scale == "none" else 300
    cfg = default_config().replace(n_robots=n, arena_scale=scale, game="spatial", p_s=0.002,
                                   t_max=1500.0, record_trajectories=True)
    tables = run(cfg, 3).tables
    snap = tables["snapshots"].to_pandas()
    seg = tables["segments"].to_pandas()
    checked = 0
    for row in snap[snap.t < snap.t.max()].itertuples():
        live = seg[(seg.t0 <= row.t) & (row.t < seg.t1)]
        assert live.robot.nunique() == n  # one segment per robot at every instant
        assert row.n_in_nest == int((live.area == "nest").sum())
        assert row.n_in_sources == int(live.area.isin(["A", "B"]).sum())
        checked += row.n_in_nest + row.n_in_sources > 0
    assert checked > 0.9 * len(snap) and snap.n_in_sources.max() > 0
