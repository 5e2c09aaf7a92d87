"""analysis.claims on constructed data: at 10 runs noise gives 'inconclusive', never a false
verdict; a clear effect at large n holds; a clear contrary effect does not hold."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from abm.store import Store
from analysis import claims as cl

ROOT = Path(__file__).resolve().parent.parent
CLASS_COLUMNS = ["w_oo", "w_ox", "w_xo", "w_xx"]


def naming_runs(rng, n: int, shares: dict[str, dict[float, list[float]]],
                p_s: float = 0.001) -> pd.DataFrame:
    """``n`` converged runs per (game, p_sigma), each drawn in one class with ``shares``
    (OO, OX, XO, XX)."""
    frames = []
    for game, by_sigma in shares.items():
        for p_sigma, probs in by_sigma.items():
            w = np.eye(4)[rng.choice(4, size=n, p=probs)]
            frames.append(pd.DataFrame({
                "run_id": [f"{game}{p_sigma}-{i}" for i in range(n)], "game": game,
                "game_kind": "naming", "p_sigma": p_sigma, "p_s": p_s, "n_robots": 50,
                "t_max": 12000.0, "t_end": 3000.0, "converged": True, "t_conv": 3000.0,
                "w_e": 1, "split_at_conv": 0.05,
                **{c: w[:, k] for k, c in enumerate(CLASS_COLUMNS)}}))
    return pd.concat(frames, ignore_index=True)


def data_of(runs: pd.DataFrame) -> cl.ClaimData:
    data = cl.ClaimData(store=None)
    data.runs = runs  # cached_property: the instance attribute is the cache
    return data


def verdict(claim_id: str, runs: pd.DataFrame) -> str:
    claim = next(c for c in cl.CLAIMS if c.id == claim_id)
    return cl.evaluate_claim(claim, data_of(runs))["verdict"]


UNIFORM = [0.25, 0.25, 0.25, 0.25]


def rate(verdicts: list[str], which: str) -> float:
    return verdicts.count(which) / len(verdicts)


def test_c10_complete_share_about_40_percent():
    rng = np.random.default_rng(0)
    near = [0.35, 0.20, 0.20, 0.25]  # OX + XO = 40 %
    far = [0.25, 0.30, 0.30, 0.15]   # OX + XO = 60 %
    ten = [verdict("C10", naming_runs(rng, 10, {"spatial": {0.7: near, 0.1: near}}))
           for _ in range(80)]
    # a false verdict only in the 2.5 % tails of the simultaneous intervals
    assert cl.HOLDS not in ten and rate(ten, cl.FAILS) <= 0.025
    ten_far = [verdict("C10", naming_runs(rng, 10, {"spatial": {0.7: far, 0.1: far}}))
               for _ in range(80)]
    assert cl.HOLDS not in ten_far and rate(ten_far, cl.INCONCLUSIVE) >= 0.5
    assert verdict("C10", naming_runs(rng, 3000, {"spatial": {0.7: near, 0.1: near}})) == cl.HOLDS
    assert verdict("C10", naming_runs(rng, 3000, {"spatial": {0.7: far, 0.1: far}})) == cl.FAILS


def test_the_old_point_rule_flips_by_noise_where_the_interval_does_not():
    """The report's former check (|OX + XO - 40| <= 7 points on the point estimate) flips
    between verdicts at 10 runs; the claim's rule stays inconclusive."""
    rng = np.random.default_rng(1)
    near = [0.35, 0.20, 0.20, 0.25]
    point = []
    for _ in range(60):
        r = naming_runs(rng, 10, {"spatial": {0.7: near}})
        point.append(abs(100 * (r.w_ox.sum() + r.w_xo.sum()) / len(r) - 40) <= 7)
        assert verdict("C10", r) != cl.HOLDS
    assert 0.1 < np.mean(point) < 0.9  # x = 4 of 10 only: P = 0.25


def test_c5_uniform_classes():
    rng = np.random.default_rng(2)
    ten = [verdict("C5", naming_runs(rng, 10, {"classic": {0.7: UNIFORM, 0.1: UNIFORM}}))
           for _ in range(60)]
    assert cl.HOLDS not in ten and rate(ten, cl.FAILS) <= 0.05
    big = {"classic": {0.7: UNIFORM, 0.1: UNIFORM}}
    assert verdict("C5", naming_runs(rng, 4000, big)) == cl.HOLDS
    skewed = [0.45, 0.2, 0.2, 0.15]
    assert verdict("C5", naming_runs(rng, 4000, {"classic": {0.7: skewed, 0.1: UNIFORM}})
                   ) == cl.FAILS
    # slightly non-uniform at large n: chi-square rejects, every share stays near 25 %
    slight = [0.28, 0.25, 0.25, 0.22]
    assert verdict("C5", naming_runs(rng, 8000, {"classic": {0.7: slight, 0.1: slight}})
                   ) == cl.INCONCLUSIVE


def test_c9_a_directional_comparison_between_conditions():
    rng = np.random.default_rng(3)
    weak, strong = [0.4, 0.25, 0.25, 0.10], [0.35, 0.25, 0.2, 0.20]  # XX lower under weak
    claim = {"spatial": {0.1: weak, 0.7: strong}}
    contrary = {"spatial": {0.1: strong, 0.7: weak}}
    ten = [verdict("C9", naming_runs(rng, 10, claim)) for _ in range(80)]
    assert rate(ten, cl.FAILS) <= 0.025 and rate(ten, cl.INCONCLUSIVE) >= 0.9
    ten = [verdict("C9", naming_runs(rng, 10, contrary)) for _ in range(80)]
    assert rate(ten, cl.HOLDS) <= 0.025
    assert verdict("C9", naming_runs(rng, 2000, claim)) == cl.HOLDS
    assert verdict("C9", naming_runs(rng, 2000, contrary)) == cl.FAILS


def test_c7_and_c8_favoured_and_disfavoured_classes():
    rng = np.random.default_rng(4)
    paper = [0.45, 0.22, 0.22, 0.11]
    flat = [0.22, 0.26, 0.26, 0.26]
    for cid in ("C7", "C8"):
        assert verdict(cid, naming_runs(rng, 3000, {"spatial": {0.7: paper, 0.1: paper}})
                       ) == cl.HOLDS
        assert verdict(cid, naming_runs(rng, 3000, {"spatial": {0.7: flat, 0.1: paper}})
                       ) == cl.FAILS
        ten = [verdict(cid, naming_runs(rng, 10, {"spatial": {0.7: paper, 0.1: paper}}))
               for _ in range(40)]
        assert rate(ten, cl.FAILS) <= 0.05


def category_runs(rng, n: int, slope: float, noise: float = 0.05) -> pd.DataFrame:
    rows = []
    for r0 in (0.2, 0.3, 0.4):
        for p_s in (0.0003, 0.002):
            for i in range(n):
                rows.append({"run_id": f"{r0}-{p_s}-{i}", "game": "category",
                             "game_kind": "category", "r0": r0, "p_s": p_s, "p_sigma": 0.0,
                             "n_robots": 50, "t_max": 40000.0, "t_end": 40000.0,
                             "final_position_error": 0.2 + slope * (r0 - 0.3)
                             + rng.normal(0, noise),
                             "final_radius": r0 * 1.4 + rng.normal(0, noise)})
    return pd.DataFrame(rows)


def test_c35_a_trend_in_r0():
    rng = np.random.default_rng(5)

    def v(runs):
        data = data_of(runs)
        data.category = runs
        return cl.evaluate_claim(next(c for c in cl.CLAIMS if c.id == "C35"), data)["verdict"]

    null = [v(category_runs(rng, 10, 0.0)) for _ in range(80)]
    assert rate(null, cl.HOLDS) <= 0.025 and rate(null, cl.FAILS) <= 0.05
    weak_effect = [v(category_runs(rng, 10, 0.05)) for _ in range(80)]
    assert rate(weak_effect, cl.FAILS) <= 0.025
    assert v(category_runs(rng, 200, 0.3)) == cl.HOLDS
    assert v(category_runs(rng, 200, -0.3)) == cl.FAILS


def test_simultaneous_intervals_widen_with_the_number_of_parts():
    rng = np.random.default_rng(6)
    runs = naming_runs(rng, 400, {"spatial": {0.7: [0.3, 0.2, 0.2, 0.3]}})
    claim = next(c for c in cl.CLAIMS if c.id == "C7")
    data = data_of(runs)
    one = cl.evaluate_claim(claim, data)
    wide = cl.evaluate_claim(claim, data, alpha=0.05 / 10)
    assert wide["hi"] - wide["lo"] > one["hi"] - one["lo"] > 0


def test_missing_runs_are_not_measured_with_the_reason():
    runs = naming_runs(np.random.default_rng(7), 10, {"classic": {0.7: UNIFORM}})
    row = cl.evaluate_claim(next(c for c in cl.CLAIMS if c.id == "C7"), data_of(runs))
    assert row["verdict"] == cl.NOT_MEASURED and "spatial-game runs" in row["detail"]


def test_category_convergence_losses_replays_the_events():
    # 2 robots; category convergence at t = 5 (each holds one A and one B category), lost at
    # t = 8 when robot 1 creates a second A category, regained at t = 10 (merged into one)
    ev = pd.DataFrame([
        (1.0, 0, 0, "created", "A"), (2.0, 0, 1, "created", "B"), (3.0, 1, 2, "created", "A"),
        (5.0, 1, 3, "created_heard", "B"), (6.0, 0, 0, "collapsed", "A"),
        (8.0, 1, 4, "created", "A"), (10.0, 1, 2, "merged", "A"), (10.0, 1, 4, "absorbed", "A"),
    ], columns=["t", "robot", "category", "event", "source"]).assign(run_id="r")
    runs = pd.DataFrame([{"run_id": "r", "n_robots": 2, "t_word_conv": 30.0, "t_end": 30.0}])
    out = cl.category_convergence_losses(ev, runs).iloc[0]
    assert out.t_cat_conv == 5.0 and out.lost and out.t_lost == 8.0 and out.regained
    assert out.duration == 2.0
    # never regained: censored at the end of the run
    out = cl.category_convergence_losses(ev[ev.t < 10], runs).iloc[0]
    assert out.lost and not out.regained and out.duration == 22.0


def test_every_claim_of_the_model_document_is_evaluated_with_a_rule():
    model = (ROOT / "docs" / "model.md").read_text()
    ids = re.findall(r"^\| (C\d+) \|", model, flags=re.M)
    assert ids == [f"C{i}" for i in range(1, 39)]
    assert [c.id for c in cl.CLAIMS] == ids
    assert all(len(cl.RULES[i]) > 40 for i in ids)


def test_evaluate_claims_on_a_subset_of_a_database(tmp_path):
    """The same database: at 10 runs per condition C9 cannot tell, at 1000 it holds."""
    rng = np.random.default_rng(8)
    runs = naming_runs(rng, 1000, {"spatial": {0.1: [0.4, 0.25, 0.25, 0.10],
                                               0.7: [0.35, 0.25, 0.2, 0.20]}})
    runs = runs.assign(experiment="constructed", seed=runs.run_id.str.split("-").str[1]
                       .astype(int), status="ok", w_e=1)
    db = tmp_path / "c.duckdb"
    with Store(db) as store:
        store.con.register("incoming", runs)
        store.con.execute("INSERT INTO runs BY NAME SELECT * FROM incoming")
    with Store(db, read_only=True) as store:
        full = cl.evaluate_claims(store, ids=["C9", "C1"]).set_index("id")
        few = cl.evaluate_claims(store, "seed < 10", ids=["C9"]).set_index("id")
        listed = cl.evaluate_claims(store, run_ids=list(runs.run_id[runs.seed < 10]),
                                   ids=["C9"]).set_index("id")
        assert store.query("SELECT count(*) AS n FROM runs").n[0] == 2000  # left as it was
    assert list(full.columns) == cl.COLUMNS[1:]
    assert full.loc["C9", "verdict"] == cl.HOLDS and full.loc["C9", "n"] == 2000
    assert full.loc["C1", "verdict"] == cl.NOT_MEASURED
    assert few.loc["C9", "verdict"] == cl.INCONCLUSIVE and few.loc["C9", "n"] == 20
    assert listed.loc["C9", "estimate"] == pytest.approx(few.loc["C9", "estimate"])
