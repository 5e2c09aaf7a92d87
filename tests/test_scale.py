"""The scaled arena's study: a Dask sweep writes the pool's tables, and the generated
results page (analysis/scale.py) says what the database holds."""

from __future__ import annotations

import json
import math

import pandas as pd
import pytest

from abm.config import build_experiment
from abm.store import Store
from abm.sweep import sweep
from analysis import scale

TABLES = ("runs", "games", "words", "word_events", "snapshots", "commitment_events",
          "messages")
VOLATILE = {"wall_s", "started_at", "host"}


def small_study():
    """200 robots: above BRUTE_FORCE_N, so the workers query the spatial index."""
    data = {"experiment": "scale_naming_n200", "n_robots": 200, "arena_scale": "density",
            "p_s": 0.01, "t_max": 700.0, "grid": {"game": ["classic", "spatial"]}}
    return build_experiment(data, "scale_naming_n200", seeds=1)


def dump(db) -> dict[str, pd.DataFrame]:
    with Store(db, read_only=True) as store:
        out = {}
        for table in TABLES:
            df = store.query(f"SELECT * FROM {table}")
            df = df.drop(columns=[c for c in VOLATILE if c in df.columns])
            out[table] = df.sort_values(list(df.columns)).reset_index(drop=True)
        return out


@pytest.fixture(scope="module")
def pool_db(tmp_path_factory):
    db = tmp_path_factory.mktemp("pool") / "s.duckdb"
    report = sweep(small_study().run_specs(), db, workers=2, progress=False)
    assert report.done == 2 and report.failed == 0
    return db


def test_a_dask_sweep_writes_the_same_tables_as_the_pool(pool_db, tmp_path):
    pytest.importorskip("dask.distributed")
    db = tmp_path / "d.duckdb"
    report = sweep(small_study().run_specs(), db, workers=2, dask="local", progress=False)
    assert report.done == 2 and report.failed == 0
    pool, dask = dump(pool_db), dump(db)
    assert len(pool["games"]) > 0
    for table in TABLES:
        pd.testing.assert_frame_equal(pool[table], dask[table], check_dtype=False)


def test_the_scale_page_counts_what_the_database_holds(pool_db, tmp_path):
    runs = scale.load_runs(pool_db)
    summary = scale.summarise(runs)
    with Store(pool_db, read_only=True) as store:
        truth = store.query("SELECT game, count(*) AS runs, sum(converged::INT) AS conv, "
                            "median(t_conv - t_warmup) FILTER (WHERE converged) AS med "
                            "FROM runs GROUP BY game ORDER BY game")
        games = store.query("SELECT count(*) AS n FROM games").n[0]
    assert summary.game.tolist() == truth.game.tolist()
    assert summary.runs.tolist() == truth.runs.tolist()
    assert summary.converged.tolist() == truth.conv.tolist()
    assert (summary.censored == summary.runs - summary.converged).all()
    for got, want in zip(summary.t_conv_median, truth.med, strict=True):
        assert got == pytest.approx(want) if pd.notna(want) else pd.isna(got)
    assert runs.games.sum() == games
    classed = summary.classed.to_numpy()
    shares = summary[["oo", "ox", "xo", "xx"]].sum(axis=1).to_numpy()
    assert ((classed == 0) | (abs(shares - 1.0) < 1e-9)).all()  # weights sum to one
    page = scale.render(summary, pool_db, "fig.png")
    for r in summary.itertuples():
        assert f"| {r.game} | {r.n} | {r.runs} | {r.converged} | {r.censored} |" in page
    scale.figure(summary, tmp_path / "fig.png")
    assert (tmp_path / "fig.png").stat().st_size > 1000


def test_the_scale_page_measures_where_the_robots_are(pool_db, tmp_path):
    """Shares and densities equal a direct computation: each run's mean of n_in_nest and
    n_in_sources after warm-up, divided by N and by the areas of the run's world."""
    import math

    from abm.config import make_config

    occ = scale.load_occupancy(pool_db)
    with Store(pool_db, read_only=True) as store:
        truth = store.query(
            "SELECT r.run_id, r.config_json, avg(s.n_in_nest) AS nest, "
            "avg(s.n_in_sources) AS sources FROM runs r JOIN snapshots s USING (run_id) "
            "WHERE s.t >= r.t_warmup GROUP BY ALL ORDER BY r.run_id")
    assert occ.run_id.tolist() == truth.run_id.tolist()
    for got, want in zip(occ.itertuples(), truth.itertuples(), strict=True):
        cfg = make_config(json.loads(want.config_json))
        area = math.pi * cfg.world.area_radius**2  # each of the three areas
        assert got.share_nest == pytest.approx(want.nest / cfg.n_robots)
        assert got.share_sources == pytest.approx(want.sources / cfg.n_robots)
        assert got.share_nest + got.share_sources + got.share_between == pytest.approx(1.0)
        assert got.density_nest == pytest.approx(want.nest / area)
        assert got.density_sources == pytest.approx(want.sources / (2 * area))
        assert 0 < got.share_nest < 1 and got.density_nest > 0
    summary = scale.summarise_occupancy(occ)
    for r in summary.itertuples():
        runs = occ[(occ.game == r.game) & (occ.n_robots == r.n)]
        assert r.runs == len(runs)
        assert r.density_nest == pytest.approx(runs.density_nest.mean())
    page = scale.render(scale.summarise(scale.load_runs(pool_db)), pool_db, "fig.png", summary)
    assert "## Where the robots are" in page
    for r in summary.itertuples():
        assert f"| {r.game} | {r.n} | {r.runs} | {100 * r.share_nest:.0f} % [" in page
    scale.figure(scale.summarise(scale.load_runs(pool_db)), tmp_path / "f.png", summary)
    assert (tmp_path / "f.png").stat().st_size > 1000


def test_summaries_count_censored_runs_and_weigh_the_classes():
    nan = float("nan")
    runs = pd.DataFrame({
        "game": ["spatial"] * 4, "n_robots": [50] * 4, "seed": range(4),
        "converged": [True, True, True, False], "t_conv": [1200.0, 1400.0, 3200.0, nan],
        "t_warmup": [200.0] * 4, "t_end": [1200.0, 1400.0, 3200.0, 12000.0],
        "w_oo": [1.0, 0.5, nan, nan], "w_ox": [0.0, 0.5, nan, nan],
        "w_xo": [0.0, 0.0, nan, nan], "w_xx": [0.0, 0.0, nan, nan],
        "wall_s": [1.0] * 4, "games": [100, 120, 300, 999]})
    row = scale.summarise(runs).iloc[0]
    assert (row.runs, row.converged, row.censored, row.classed) == (4, 3, 1, 2)
    assert row.t_conv_median == 1200.0  # of 1000, 1200, 3000 s after warm-up
    assert row.t_conv_median_censored == 2100.0  # 1000, 1200, 3000, > 12000
    assert row.games_median == 120
    assert (row.oo, row.ox, row.xo, row.xx) == (0.75, 0.25, 0.0, 0.0)
    page = scale.render(scale.summarise(runs), "x.duckdb", "f.png")
    assert "spatial N = 50: 1 of 4" in page  # censored runs are reported


def test_the_time_breakdown_sums_the_runs_wall_clock_per_experiment(pool_db):
    from analysis.breakdown import time_breakdown

    with Store(pool_db, read_only=True) as store:
        table = time_breakdown(store)
        truth = store.query("SELECT experiment, count(*) AS n, sum(wall_s) AS w, "
                            "sum(n_events) AS e FROM runs GROUP BY experiment")
    lines = table.splitlines()
    assert lines[0].startswith("| experiment | runs | simulation wall (s) |")
    for r in truth.itertuples():
        row = next(line for line in lines if line.startswith(f"| {r.experiment} |"))
        cells = [c.strip() for c in row.strip("|").split("|")]
        assert int(cells[1]) == r.n and float(cells[2]) == pytest.approx(r.w, abs=0.05)
        assert cells[3] == "100.0%" and int(cells[7]) == r.e
    assert lines[-1].startswith(f"| total | {int(truth.n.sum())} |")


def test_the_bias_reading_gives_the_difference_its_interval_and_a_verdict():
    """First letter O in 60 of 100 spatial runs against 40 of 100 classic runs: difference
    +0.20, z = 2.8, Newcombe's interval from the two Wilson intervals; at 51 against 49
    no N is beyond |z| = 2."""
    from analysis.stats import share_difference

    def runs(o_spatial: int, o_classic: int) -> pd.DataFrame:
        rows = []
        for game, o in (("spatial", o_spatial), ("classic", o_classic)):
            for k in range(100):
                rows.append({"game": game, "n_robots": 1000, "seed": k, "converged": True,
                             "t_conv": 1000.0, "t_warmup": 200.0, "t_end": 1000.0,
                             "w_oo": 1.0 if k < o else 0.0, "w_ox": 0.0, "w_xo": 0.0,
                             "w_xx": 0.0 if k < o else 1.0, "wall_s": 1.0, "games": 10})
        return pd.DataFrame(rows)

    page = scale.render(scale.summarise(runs(60, 40)), "x.duckdb", "f.png")
    iv = share_difference(60, 100, 40, 100)
    assert (f"in 0.60 of spatial against 0.40 of classic runs (difference +0.20, 95 % "
            f"interval [{iv.lo:+.2f}, {iv.hi:+.2f}], z = 2.8)") in page
    assert "beyond |z| = 2 at N = 1000, of 1 sizes compared" in page
    assert "0.05 at n = 100." in page
    page = scale.render(scale.summarise(runs(51, 49)), "x.duckdb", "f.png")
    assert "At no N is the difference beyond |z| = 2" in page


def test_the_page_gives_the_similar_arena_its_own_section():
    """Runs of each arena are summarised apart: the similar arena's table, figure,
    occupancy and reading follow the scaled arena's, with their own numbers."""
    def runs(t_conv: float, n: int) -> pd.DataFrame:
        return pd.DataFrame([{
            "game": game, "n_robots": n, "seed": k, "converged": True, "t_conv": t_conv,
            "t_warmup": 200.0, "t_end": t_conv, "w_oo": 1.0, "w_ox": 0.0, "w_xo": 0.0,
            "w_xx": 0.0, "wall_s": 1.0, "games": 10 * n} for game in ("classic", "spatial")
            for k in range(5)])

    scaled = scale.summarise(pd.concat([runs(1200.0, 50), runs(800.0, 1000)]))
    similar = scale.summarise(pd.concat([runs(1200.0, 50), runs(3200.0, 1000)]))
    occupancy = pd.DataFrame([{"game": "classic", "n": 1000, "runs": 5,
                               **{f"{c}{end}": v for c, v in
                                  (("share_nest", 0.13), ("share_sources", 0.07),
                                   ("share_between", 0.8), ("density_nest", 22.0),
                                   ("density_sources", 6.0))
                                  for end in ("", "_lo", "_hi")}}])
    page = scale.render(scaled, "x.duckdb", "a.png", None, (similar, occupancy, "b.png"))
    head, tail = page.split("## The similar arena")
    assert "| classic | 1000 | 5 | 5 | 0 | 600 |" in head  # 800 - 200 s
    assert "| classic | 1000 | 5 | 5 | 0 | 3000 |" in tail
    assert "![convergence and classes against N, similar arena](b.png)" in tail
    assert "### Where the robots are" in tail and "`arena_scale: similar`" in tail
    assert "| classic | 1000 | 5 | 13 % [13, 13] |" in tail
    # t* - t_warmup 1000 s at N = 50 and 3000 s at N = 1000: N^0.37 on the similar arena
    assert f"t* - t_warmup ~ N^{math.log(3) / math.log(20):.2f}" in tail
    assert "The similar arena" not in scale.render(scaled, "x.duckdb", "a.png")
