"""The queries of sql/ against the same numbers computed in pandas from the raw tables."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from abm.config import build_experiment
from abm.store import Store, read_sql_file
from abm.sweep import sweep

WINDOW = 250.0


@pytest.fixture(scope="module")
def store(tmp_path_factory):
    db = tmp_path_factory.mktemp("sql") / "sql.duckdb"
    exp = build_experiment({"experiment": "sql", "game": "spatial", "p_s": 0.002,
                            "record_contacts": True, "grid": {"p_sigma": [0.7, 0.1]}},
                           "sql", seeds=2)
    sweep(exp.run_specs(), db, workers=2, progress=False)
    with Store(db, read_only=True) as s:
        yield s


def test_exchange_rates_count_games_and_moves_per_window(store):
    rates = store.query(read_sql_file("exchange_rates.sql"), {"window": WINDOW})
    runs = store.query("SELECT run_id, p_sigma, t_end FROM runs")
    games = store.query("SELECT g.*, r.p_sigma FROM games g JOIN runs r USING (run_id)")
    events = store.query("SELECT e.*, r.p_sigma FROM commitment_events e JOIN runs r "
                         "USING (run_id) ORDER BY run_id, robot, t")
    for p_sigma, cond in runs.groupby("p_sigma"):
        g = games[(games.p_sigma == p_sigma) & (games.speaker_state != "U")
                  & (games.hearer_state != "U")]
        committed = events[(events.p_sigma == p_sigma) & (events.new_state != "U")]
        previous = committed.groupby(["run_id", "robot"]).new_state.shift()
        moves = committed[previous.notna() & (previous != committed.new_state)]
        for t in (500.0, 1000.0):
            seconds = np.clip(cond.t_end - t, 0, WINDOW).sum()
            in_window = (g.t >= t) & (g.t < t + WINDOW)
            expected = {
                "within": (in_window & (g.speaker_state == g.hearer_state)).sum() / seconds,
                "between": (in_window & (g.speaker_state != g.hearer_state)).sum() / seconds,
                "moves": ((moves.t >= t) & (moves.t < t + WINDOW)).sum() / seconds,
            }
            got = rates[(rates.p_sigma == p_sigma) & (rates.t == t)].set_index("kind").rate
            for kind, value in expected.items():
                assert got[kind] == pytest.approx(value, rel=1e-9, abs=1e-12), (p_sigma, t, kind)


def test_games_between_populations_per_run(store):
    table = store.query(read_sql_file("games_between_populations.sql"), {"run_id": "%"})
    games = store.query("SELECT * FROM games")
    for row in table.itertuples():
        g = games[games.run_id == row.run_id]
        committed = (g.speaker_state != "U") & (g.hearer_state != "U")
        assert row.games == len(g)
        assert row.within == (committed & (g.speaker_state == g.hearer_state)).sum()
        assert row.between == (committed & (g.speaker_state != g.hearer_state)).sum()
        assert row.with_uncommitted == (~committed).sum()


def test_contacts_of_a_run(store):
    run_id = store.query("SELECT run_id FROM runs LIMIT 1").run_id[0]
    table = store.query(read_sql_file("contacts_of_run.sql"), {"run_id": run_id})
    raw = store.query("SELECT * FROM contacts WHERE run_id = ?", [run_id])
    assert table.contacts.sum() == len(raw)
    assert table.seconds.sum() == pytest.approx((raw.t_end - raw.t_start).sum(), abs=0.01 * len(
        table))


def test_category_summary_aggregates_the_category_outcomes(tmp_path):
    db = tmp_path / "cat.duckdb"
    exp = build_experiment({"experiment": "cat", "game": "category", "p_s": 0.002,
                            "p_sigma": 0.0, "t_max": 6000, "grid": {"r0": [0.3, 0.4]}},
                           "cat", seeds=3)
    sweep(exp.run_specs(), db, workers=2, progress=False)
    with Store(db, read_only=True) as s:
        summary = s.query(read_sql_file("category_summary.sql"))
        runs = s.query(read_sql_file("category_outcomes.sql"))
    assert list(summary.r0) == [0.3, 0.4] and (summary.runs == 3).all()
    for row in summary.itertuples():
        g = runs[runs.r0 == row.r0]
        assert row.cat_converged == g.t_cat_conv.notna().sum()
        assert row.word_converged == g.t_word_conv.notna().sum()
        # the median of every run, the unconverged censored at t_max (none when half are)
        censored = g.t_word_conv.fillna(float("inf")).quantile(0.5, interpolation="lower")
        if row.word_converged * 2 > row.runs:
            assert row.median_t_word == pytest.approx(censored)
        else:
            assert pd.isna(row.median_t_word)
        assert row.position_error == pytest.approx(g.final_position_error.mean(), abs=5e-4)
        assert row.radius_over_r0 == pytest.approx(g.final_radius.mean() / row.r0, abs=5e-3)
