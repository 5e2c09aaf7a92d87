"""The last two words and the class (docs/model.md §7): every tie branch, and SQL agreeing with
the in-run computation."""

from __future__ import annotations

import math

import pandas as pd
import pyarrow as pa
import pytest

from abm.config import build_experiment, default_config
from abm.games.classification import class_weights, classify
from abm.store import Store, read_sql_file
from abm.sweep import sweep


@pytest.mark.parametrize("f_src,sel_conv,e_src,sel_t2,expected", [
    ("A", "A", "A", "A", {"OO": 1}),
    ("A", "A", "B", "A", {"OX": 1}),
    ("B", "A", "A", "A", {"XO": 1}),
    ("B", "A", "B", "A", {"XX": 1}),
    ("A", "A", "B", "B", {"OO": 1}),  # the selected source changed between t2 and t*
    ("A", "tie", "A", "A", {"OO": 0.5, "XO": 0.5}),  # first letter read at a tie
    ("A", "B", "B", "tie", {"XO": 0.5, "XX": 0.5}),  # second letter read at a tie
    ("A", "tie", "A", "tie", {"OO": 0.5, "XX": 0.5}),  # both tied, same-source pair
    ("B", "tie", "B", "tie", {"OO": 0.5, "XX": 0.5}),
    ("A", "tie", "B", "tie", {"OX": 0.5, "XO": 0.5}),  # both tied, cross pair
    ("B", "tie", "A", "tie", {"OX": 0.5, "XO": 0.5}),
])
def test_class_weights_follow_every_tie_rule(f_src, sel_conv, e_src, sel_t2, expected):
    weights = class_weights(f_src, sel_conv, e_src, sel_t2)
    assert weights == {c: expected.get(c, 0.0) for c in ("OO", "OX", "XO", "XX")}
    assert math.isclose(sum(weights.values()), 1.0)


# synthetic runs: (word_events, word sources, tiebreak keys, commitments, t_conv)
A, B = 1, 2
SYNTHETIC = {
    # vocabulary 0,1,2 -> {0,1} at t=30 -> {0} at t=50: t2 = 30; A selected throughout
    "two_word_period": (
        [(1, 0, "created", 0, 1), (2, 1, "created", 0, 2), (3, 2, "created", 0, 3),
         (30, 2, "extinct", 1, 2), (50, 1, "extinct", 2, 1)],
        {0: A, 1: B, 2: A}, {0: .1, 1: .2, 2: .3},
        [(5, 0, A), (6, 0, A), (7, 0, B)], 60.0),
    # {0,1,2} -> {0} in one step at t=40: the tie goes to the word with more holders
    "direct_drop_holders": (
        [(1, 0, "created", 0, 1), (2, 1, "created", 0, 2), (3, 2, "created", 0, 3),
         (40, 1, "extinct", 3, 2), (40, 2, "extinct", 1, 1)],
        {0: A, 1: B, 2: A}, {0: .1, 1: .2, 2: .9},
        [(5, 0, B), (6, 0, B), (7, 0, A)], 45.0),
    # same instant, same holders: the random key decides (word 2 has the larger key)
    "direct_drop_key": (
        [(1, 0, "created", 0, 1), (2, 1, "created", 0, 2), (3, 2, "created", 0, 3),
         (40, 1, "extinct", 1, 2), (40, 2, "extinct", 1, 1)],
        {0: A, 1: B, 2: A}, {0: .1, 1: .2, 2: .9},
        [(5, 0, B)], 45.0),
    # a tie at t* and at t2 (nobody committed), cross pair
    "both_tied": (
        [(1, 0, "created", 0, 1), (2, 1, "created", 0, 2), (9, 1, "extinct", 1, 1)],
        {0: A, 1: B}, {0: .5, 1: .5}, [], 10.0),
    # the vocabulary grew back to three words before the final drop: the earlier
    # two-word period (t=2 to 20) must not count
    "earlier_period_ignored": (
        [(1, 0, "created", 0, 1), (2, 1, "created", 0, 2), (20, 2, "created", 0, 3),
         (25, 1, "extinct", 1, 2), (33, 2, "extinct", 1, 1)],
        {0: B, 1: A, 2: B}, {0: .5, 1: .5, 2: .5}, [(3, 0, B), (22, 0, A), (24, 0, A)], 40.0),
    # only one word was ever created
    "single_word": ([(1, 0, "created", 0, 1)], {0: A}, {0: .5}, [(5, 0, A)], 30.0),
    # a commitment change at exactly t2 counts at t2
    "change_at_t2": (
        [(1, 0, "created", 0, 1), (2, 1, "created", 0, 2), (3, 2, "created", 0, 3),
         (30, 2, "extinct", 1, 2), (50, 1, "extinct", 2, 1)],
        {0: B, 1: B, 2: A}, {0: .1, 1: .2, 2: .3}, [(5, 0, A), (30, 0, B), (30, 0, B)], 60.0),
}
EXPECTED = {
    "two_word_period": dict(w_f=0, w_e=1, t2=30, direct_drop=False, label="OX"),
    "direct_drop_holders": dict(w_f=0, w_e=1, t2=40, direct_drop=True, label="XO"),
    "direct_drop_key": dict(w_f=0, w_e=2, t2=40, direct_drop=True, label="XX"),
    "both_tied": dict(w_f=0, w_e=1, t2=2, direct_drop=False, label="tie"),
    "earlier_period_ignored": dict(w_f=0, w_e=2, t2=25, direct_drop=False, label="XX"),
    "single_word": dict(w_f=0, w_e=None, t2=None, direct_drop=None, label=None),
    "change_at_t2": dict(w_f=0, w_e=1, t2=30, direct_drop=False, label="OO"),
}


@pytest.mark.parametrize("name", list(SYNTHETIC))
def test_classification_of_hand_made_histories(name):
    events, sources, keys, commitments, t_conv = SYNTHETIC[name]
    result = classify(events, sources, keys, commitments, t_conv)
    got = {k: getattr(result, k) for k in ("w_f", "w_e", "t2", "direct_drop")}
    got["label"] = result.label
    assert got == EXPECTED[name]


def test_unconverged_runs_have_no_class():
    result = classify([(1, 0, "created", 0, 1)], {0: A}, {0: .5}, [], None)
    assert not result.converged and result.label is None


def synthetic_tables(name: str) -> dict[str, pa.Table]:
    events, sources, keys, commitments, t_conv = SYNTHETIC[name]
    cfg = default_config().replace(game="classic").to_dict()
    state = {0: "U", 1: "A", 2: "B"}
    return {
        "runs": pa.Table.from_pylist([{"run_id": name, "experiment": "synthetic", "seed": 0,
                                       "status": "ok", "converged": True, "t_conv": t_conv,
                                       **cfg}]),
        "words": pa.Table.from_pylist([
            {"run_id": name, "word": w, "t_created": 0.0, "creator": 0,
             "source": state[s], "creator_state": "U", "how": "speaking", "tiebreak": keys[w]}
            for w, s in sources.items()]),
        "word_events": pa.Table.from_pylist([
            {"run_id": name, "seq": i, "t": float(t), "word": w, "event": e,
             "holders_before": h if e == "extinct" else None, "vocab_size": size}
            for i, (t, w, e, h, size) in enumerate(events)]),
        "commitment_events": pa.Table.from_pylist([
            {"run_id": name, "t": float(t), "robot": i, "old_state": state[o],
             "new_state": state[n], "cause": "discovery", "partner": None}
            for i, (t, o, n) in enumerate(commitments)],
            schema=pa.schema([("run_id", pa.string()), ("t", pa.float64()),
                              ("robot", pa.int32()), ("old_state", pa.string()),
                              ("new_state", pa.string()), ("cause", pa.string()),
                              ("partner", pa.int32())])),
    }


def compare_sql_with_runs(store: Store, expected: pd.DataFrame) -> int:
    sql = store.query(read_sql_file("last_two_words.sql")).set_index("run_id")
    checked = 0
    for row in expected.itertuples():
        got = sql.loc[row.run_id]
        for col in ("w_f", "w_e", "w_f_source", "w_e_source", "t2", "direct_drop",
                    "selected_at_conv", "selected_at_t2", "w_oo", "w_ox", "w_xo", "w_xx"):
            a, b = getattr(row, col), got[col]
            if pd.isna(a) or pd.isna(b):
                assert pd.isna(a) and pd.isna(b), (row.run_id, col, a, b)
            elif isinstance(a, float):
                assert a == pytest.approx(b, abs=1e-9), (row.run_id, col)
            else:
                assert a == b, (row.run_id, col, a, b)
        checked += 1
    return checked


def test_sql_agrees_with_python_on_hand_made_histories(tmp_path):
    rows = []
    with Store(tmp_path / "syn.duckdb") as store:
        for name in SYNTHETIC:
            store.write_run(synthetic_tables(name))
            events, sources, keys, commitments, t_conv = SYNTHETIC[name]
            rows.append({"run_id": name, **classify(events, sources, keys, commitments,
                                                    t_conv).columns()})
        assert compare_sql_with_runs(store, pd.DataFrame(rows)) == len(SYNTHETIC)


def test_sql_agrees_with_the_in_run_classification_on_real_runs(tmp_path):
    db = tmp_path / "real.duckdb"
    exp = build_experiment({"experiment": "cls", "grid": {
        "game": ["classic", "spatial"], "p_sigma": [0.7, 0.1], "p_s": [0.001, 0.002]}},
        "cls", seeds=3)
    sweep(exp.run_specs(), db, workers=2, progress=False)
    with Store(db, read_only=True) as store:
        runs = store.query("SELECT * FROM runs WHERE converged")
        assert len(runs) >= 20
        assert compare_sql_with_runs(store, runs) == len(runs)
        classes = set(runs["class"].dropna())
        assert len(classes) >= 2


def test_the_second_letter_reads_t2_or_t_conv_as_the_option_says():
    """docs/model.md §12.3 on a hand-made history: the vocabulary is {0, 1} from t = 30 (t2)
    to t = 50, when word 1 (source B) vanishes; B is selected at t2, A at convergence."""
    events = [(1, 0, "created", 0, 1), (2, 1, "created", 0, 2), (30, 2, "created", 0, 3),
              (31, 2, "extinct", 1, 2), (50, 1, "extinct", 2, 1)]
    sources, keys = {0: A, 1: B, 2: A}, {0: .1, 1: .2, 2: .3}
    commitments = [(5, 0, B), (40, 0, A), (41, 0, A)]  # B leads at t2 = 31, A at t* = 60
    at_t2 = classify(events, sources, keys, commitments, 60.0, second_letter_at="t2")
    at_conv = classify(events, sources, keys, commitments, 60.0, second_letter_at="t_conv")
    assert (at_t2.t2, at_t2.selected_at_t2, at_t2.selected_at_conv) == (31, "B", "A")
    assert at_t2.label == "OO"  # w_e (B) matches the source selected at t2 (B)
    assert at_conv.label == "OX"  # ... but not the one selected at convergence (A)
    # each keeps the other's weights, so one run serves both readings
    assert at_t2.weights_t_conv == at_conv.weights and at_conv.columns()["w_ox_t_conv"] == 1.0
    # a tie at t_conv: with both letters read there, the both-tied rule applies
    tied = [(5, 0, B), (40, 0, A)]  # one A, one B at t*; B alone at t2
    cross = classify(events, sources, keys, tied, 60.0, second_letter_at="t_conv")
    assert cross.weights == {"OO": 0.0, "OX": 0.5, "XO": 0.5, "XX": 0.0}  # a cross pair
    assert classify(events, sources, keys, tied, 60.0).weights["XO"] == 0.5  # t2: B is O


def test_sql_follows_each_runs_second_letter_rule(tmp_path):
    db = tmp_path / "t_conv.duckdb"
    exp = build_experiment({"experiment": "tconv", "game": "spatial", "p_s": 0.002,
                            "p_sigma": 0.1, "grid": {"second_letter_at": ["t2", "t_conv"]}},
                           "tconv", seeds=5)
    sweep(exp.run_specs(), db, workers=2, progress=False)
    with Store(db, read_only=True) as store:
        runs = store.query("SELECT * FROM runs WHERE converged AND w_e IS NOT NULL")
        assert len(runs) >= 6 and set(runs.second_letter_at) == {"t2", "t_conv"}
        assert compare_sql_with_runs(store, runs) == len(runs)
        # the same seed gives the same run under both rules: only the class may differ
        pairs = runs.pivot(index="seed", columns="second_letter_at", values="t_conv").dropna()
        assert len(pairs) >= 3 and (pairs.t2 == pairs.t_conv).all()
        tc = runs[runs.second_letter_at == "t_conv"]
        assert (tc.w_oo == tc.w_oo_t_conv).all()
