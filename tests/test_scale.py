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
from tests import conftest
from tests.conftest import dump

TABLES = ("runs", "games", "words", "word_events", "snapshots", "commitment_events",
          "messages")
VOLATILE = (*conftest.VOLATILE, "host")  # (and where each run was made)


def small_study():
    """200 robots: above BRUTE_FORCE_N, so the workers query the spatial index."""
    data = {"experiment": "scale_naming_n200", "n_robots": 200, "arena_scale": "density",
            "p_s": 0.01, "t_max": 700.0, "grid": {"game": ["classic", "spatial"]}}
    return build_experiment(data, "scale_naming_n200", seeds=1)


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
    pool, dask = dump(pool_db, TABLES, VOLATILE), dump(db, TABLES, VOLATILE)
    assert len(pool["games"]) > 0
    for table in TABLES:
        pd.testing.assert_frame_equal(pool[table], dask[table], check_dtype=False)


def test_the_scale_page_counts_what_the_database_holds(pool_db, tmp_path):
    runs = scale.load_runs(pool_db)
    summary = scale.summarise(runs)
    with Store(pool_db, read_only=True) as store:
        truth = store.query("SELECT game, count(*) AS runs, sum(converged::INT) AS conv, "
                            "quantile_disc(t_conv - t_warmup, 0.5) AS med "
                            "FROM runs GROUP BY game ORDER BY game")
        games = store.query("SELECT count(*) AS n FROM games").n[0]
    assert summary.game.tolist() == truth.game.tolist()
    assert summary.runs.tolist() == truth.runs.tolist()
    assert summary.converged.tolist() == truth.conv.tolist()
    assert (summary.censored == summary.runs - summary.converged).all()
    # without censoring a Kaplan-Meier median is the lower middle order statistic
    uncensored = (truth.conv == truth.runs).to_numpy()
    assert uncensored.any()
    assert summary.t_km[uncensored].to_numpy() == pytest.approx(truth.med[uncensored].to_numpy())
    assert runs.games.sum() == games
    classed = summary.classed.to_numpy()
    shares = summary[["oo", "ox", "xo", "xx"]].sum(axis=1).to_numpy()
    assert ((classed == 0) | (abs(shares - 1.0) < 1e-9)).all()  # weights sum to one
    fits = scale.exponents(runs)
    assert fits.empty  # one size: nothing to fit
    page = scale.render(summary, fits, pool_db, "fig.png")
    assert "too few converged runs to fit" in page
    for r in summary.itertuples():
        assert f"| {r.game} | {r.n} | {r.runs} | {r.converged} | {r.censored} |" in page
    scale.figure(summary, tmp_path / "fig.png", fits=fits)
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
    runs = scale.load_runs(pool_db)
    page = scale.render(scale.summarise(runs), scale.exponents(runs), pool_db, "fig.png",
                        summary)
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
    # Kaplan-Meier: S falls to 3/4 at 1000 s and to 1/2 at 1200 s (the censored run at
    # 11800 s stays at risk); games likewise, the censored run counting its 999 games
    assert (row.t_km, row.games_km) == (1200.0, 120.0)
    assert row.t_km_lo <= 1000.0 and row.t_km_hi >= 1200.0
    assert (row.oo, row.ox, row.xo, row.xx) == (0.75, 0.25, 0.0, 0.0)
    from analysis.stats import share

    assert (row.oo_lo, row.oo_hi) == (share(1.5, 2).lo, share(1.5, 2).hi)  # Clopper-Pearson
    assert row.xx_lo == 0.0 and 0.5 < row.xx_hi < 1.0
    page = scale.render(scale.summarise(runs), scale.exponents(runs), "x.duckdb", "f.png")
    assert "spatial N = 50: 1 of 4" in page  # censored runs are reported
    assert "| spatial | 50 | 4 | 3 | 1 | 1200 [" in page


def power_law_runs(exponents: dict[int, float], runs: int = 200, seed: int = 0,
                   t_max: float = 12000.0) -> pd.DataFrame:
    """Runs whose time from warm-up to t* is Weibull (shape 3) with a median that follows
    N^a piecewise (``exponents``: the exponent from each size to the next), censored at
    t_max; games to t* are N times the time (a robot's rate fixed)."""
    import numpy as np

    rng = np.random.default_rng(seed)
    sizes = sorted(exponents) + [None]
    median, rows = 1000.0, []
    for n, following in zip(sizes, sizes[1:], strict=False):
        t = median * rng.weibull(3.0, runs) / np.log(2) ** (1 / 3)  # median is `median`
        done = t < t_max - 200.0
        for k in range(runs):
            end = 200.0 + (t[k] if done[k] else t_max - 200.0)
            rows.append({"game": "spatial", "n_robots": n, "seed": k, "converged": done[k],
                         "t_conv": end if done[k] else math.nan, "t_warmup": 200.0,
                         "t_end": end, "games": int(n * (end - 200.0) * 0.02),
                         "w_oo": 1.0, "w_ox": 0.0, "w_xo": 0.0, "w_xx": 0.0, "wall_s": 1.0})
        if following is not None:
            median *= (following / n) ** exponents[n]
    return pd.DataFrame(rows)


def test_the_exponents_recover_a_power_law_and_detect_a_bend():
    """One power law N^0.3, about a third of the runs at N = 5000 censored at t_max: the
    overall and every local exponent are 0.3 within a few standard errors (a fit of the
    converged runs alone would fall short at the censored size), and the local intervals
    overlap. A bend (N^-0.5, then N^+0.3) gives local exponents that are their own, with
    disjoint intervals, and the page says one power law does not describe the range."""
    straight = power_law_runs({50: 0.3, 200: 0.3, 1000: 0.3, 5000: 0.0}, t_max=5000.0)
    at_5000 = straight[straight.n_robots == 5000]
    assert 0.2 < 1 - at_5000.converged.mean() < 0.4  # censored at t_max
    fits = scale.exponents(straight)
    overall = scale._overall(fits).iloc[0]
    assert abs(overall.t - 0.3) < 0.03 and overall.t_hi - overall.t_lo < 0.06
    assert abs(overall.games - 1.3) < 0.03  # games = N x time x a robot's rate
    local = fits.drop(scale._overall(fits).index)
    assert len(local) == 3 and (abs(local.t - 0.3) < 0.05).all()
    assert "their intervals overlap" in scale._fits(fits)
    bent = power_law_runs({50: -0.5, 200: -0.5, 1000: 0.3, 5000: 0.0}, t_max=40000.0)
    fits = scale.exponents(bent)
    local = fits.drop(scale._overall(fits).index).set_index("n_from")
    for n, a in ((50, -0.5), (200, -0.5), (1000, 0.3)):
        assert abs(local.t[n] - a) < 0.05
    assert local.t_hi[200] < local.t_lo[1000]
    assert "one power law does not describe the whole range" in scale._fits(fits)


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

    def render(data: pd.DataFrame) -> str:
        return scale.render(scale.summarise(data), scale.exponents(data), "x.duckdb", "f.png")

    page = render(runs(60, 40))
    iv = share_difference(60, 100, 40, 100)
    # pooled share 0.5: z = 0.2 / sqrt(0.25 * 2 / 100) = 2.83, two-sided p = 0.0047
    assert (f"in 0.60 of spatial against 0.40 of classic runs (difference +0.20, 95 % "
            f"interval [{iv.lo:+.2f}, {iv.hi:+.2f}], z = 2.8, Holm-adjusted p = 0.005)"
            ) in page
    assert "beyond |z| = 2 at N = 1000, of 1 sizes compared" in page
    assert "0.05 at n = 100." in page
    assert "z = 8.5, Holm-adjusted p < 0.001)" in render(runs(80, 20))
    page = render(runs(51, 49))
    assert "At no N is the difference beyond |z| = 2" in page
    # two sizes: Holm multiplies the smaller p by 2, the larger by 1 (kept monotone)
    two = pd.concat([runs(60, 40), runs(56, 44).assign(n_robots=200)])
    rows = scale.bias_rows(scale.summarise(two)).set_index("n")
    assert rows.p[1000] == pytest.approx(0.00468, abs=1e-4)
    assert rows.p_holm[1000] == pytest.approx(2 * rows.p[1000])
    assert rows.p_holm[200] == pytest.approx(max(rows.p[200], 2 * rows.p[1000]))
    assert rows.p[200] > 0.05  # z = 1.70
    assert "after Holm's correction for the 2 sizes it holds at N = 1000" in render(two)


def spread_runs(t_since: float, n: int, o_runs: int = 5) -> pd.DataFrame:
    """Five converged runs per game at N = ``n``, t* - t_warmup spread 0.8 to 1.2 times
    ``t_since``; the first ``o_runs`` end on OO, the others on XX."""
    return pd.DataFrame([{
        "game": game, "n_robots": n, "seed": k, "converged": True,
        "t_conv": 200.0 + t_since * (0.8 + 0.1 * k), "t_warmup": 200.0,
        "t_end": 200.0 + t_since * (0.8 + 0.1 * k), "w_oo": float(k < o_runs), "w_ox": 0.0,
        "w_xo": 0.0, "w_xx": float(k >= o_runs), "wall_s": 1.0, "games": 10 * n * (k + 1)}
        for game in ("classic", "spatial") for k in range(5)])


def test_the_page_gives_the_similar_arena_its_own_section():
    """Runs of each arena are summarised apart: the similar arena's table, figure,
    occupancy and reading follow the scaled arena's, with their own numbers."""
    scaled_runs = pd.concat([spread_runs(1000.0, 50), spread_runs(600.0, 1000)])
    similar_runs = pd.concat([spread_runs(1000.0, 50), spread_runs(3000.0, 1000)])
    scaled, similar = scale.summarise(scaled_runs), scale.summarise(similar_runs)
    occupancy = pd.DataFrame([{"game": "classic", "n": 1000, "runs": 5,
                               **{f"{c}{end}": v for c, v in
                                  (("share_nest", 0.13), ("share_sources", 0.07),
                                   ("share_between", 0.8), ("density_nest", 22.0),
                                   ("density_sources", 6.0))
                                  for end in ("", "_lo", "_hi")}}])
    page = scale.render(scaled, scale.exponents(scaled_runs), "x.duckdb", "a.png", None,
                        (similar, scale.exponents(similar_runs), occupancy, "b.png"))
    head, tail = page.split("## The similar arena")
    assert "| classic | 1000 | 5 | 5 | 0 | 600 [" in head  # the third of five times
    assert "| classic | 1000 | 5 | 5 | 0 | 3000 [" in tail
    assert "![convergence and classes against N, similar arena](b.png)" in tail
    assert "### Where the robots are" in tail and "`arena_scale: similar`" in tail
    assert "| classic | 1000 | 5 | 13 % [13, 13] |" in tail
    # each size the other's times scaled by 3: the exponent is log 3 / log 20 = 0.37
    assert f"t* - t_warmup ~ N^{math.log(3) / math.log(20):.2f} [" in tail
    assert f"t* - t_warmup ~ N^{math.log(0.6) / math.log(20):.2f} [" in head
    assert "The similar arena" not in scale.render(scaled, scale.exponents(scaled_runs),
                                                   "x.duckdb", "a.png")


def test_the_results_page_carries_the_scale_study_in_short(tmp_path):
    """docs/results.md's "At scale" section is the scale page's "In short" with its
    figures; a new scale page replaces that section alone, and a results file without it
    is left as it is."""
    def page(t_large: float) -> str:
        data = pd.concat([spread_runs(1000.0, 50, 3), spread_runs(t_large, 1000, 3)])
        return scale.render(scale.summarise(data), scale.exponents(data), "s.duckdb", "f.png")

    first = page(600.0)
    short = scale.in_short(first)
    assert short[1].startswith("- **Scaled arena (`arena_scale: density`)**:")
    assert f"convergence time ~ N^{math.log(0.6) / math.log(20):.2f} [" in short[1]
    (tmp_path / "results_scale.png").write_bytes(b"png")
    section = scale.at_scale_section(first, tmp_path)
    assert section[0] == "## At scale" and "(results_scale.png)" in "\n".join(section)
    assert "results_scale_similar.png" not in "\n".join(section)  # no such figure here
    results = tmp_path / "results.md"
    results.write_text("\n".join(["# Results", "", "## Claims", "", "a claim", "",
                                  *section, "## The other studies", "", "- links", ""]))
    assert not scale.refresh_at_scale(results, first)  # the same page: nothing to do
    assert scale.refresh_at_scale(results, page(3000.0))
    text = results.read_text()
    assert f"~ N^{math.log(3) / math.log(20):.2f} [" in text
    assert f"~ N^{math.log(0.6) / math.log(20):.2f} [" not in text
    assert text.startswith("# Results\n\n## Claims\n\na claim\n\n## At scale")
    assert text.endswith("## The other studies\n\n- links\n")
    other = tmp_path / "results_beyond.md"
    other.write_text("# Beyond\n")
    assert not scale.refresh_at_scale(other, first) and other.read_text() == "# Beyond\n"


def test_contacts_on_the_similar_arena_last_one_kth_of_the_papers(tmp_path):
    """The contacts page counts what the contacts table holds (after warm-up, ended before
    the run), and on the similar arena a contact at N = 200 (k = 2) lasts about half as
    long as at N = 50, while a robot has about twice the contacts per second and the same
    robots in range: a world without the speed scaled, or with d_I scaled too, fails."""
    data = {"experiment": "scale_contacts_similar", "arena_scale": "similar",
            "game": "spatial", "p_s": 0.001, "stop_at_convergence": False, "t_max": 800.0,
            "record_contacts": True, "grid": {"n_robots": [50, 200]}}
    db = tmp_path / "c.duckdb"
    specs = build_experiment(data, "scale_contacts_similar", seeds=2).run_specs()
    assert sweep(specs, db, workers=2, progress=False).done == 4
    contacts = scale.load_contacts(db)
    with Store(db, read_only=True) as store:
        truth = store.query(
            "SELECT r.run_id, r.n_robots, count(*) AS n, avg(c.t_end - c.t_start) AS d, "
            "sum(c.t_end - c.t_start) AS total, r.t_end - r.t_warmup AS span FROM runs r "
            "JOIN contacts c USING (run_id) WHERE c.t_start >= r.t_warmup AND "
            "c.t_end < r.t_end GROUP BY ALL ORDER BY r.n_robots, r.run_id")
    assert contacts.run_id.tolist() == truth.run_id.tolist()
    assert contacts.contacts.tolist() == truth.n.tolist()
    assert contacts.mean_duration.to_numpy() == pytest.approx(truth.d.to_numpy())
    assert contacts.rate.to_numpy() == pytest.approx(
        (2 * truth.n / (truth.n_robots * truth.span)).to_numpy())
    assert contacts.neighbours.to_numpy() == pytest.approx(
        (2 * truth.total / (truth.n_robots * truth.span)).to_numpy())
    summary = scale.summarise_contacts(contacts).set_index("n")
    assert summary.k.tolist() == pytest.approx([1.0, 2.0])
    assert summary.mean_duration[200] / summary.mean_duration[50] == pytest.approx(0.5, rel=0.2)
    assert summary.rate[200] / summary.rate[50] == pytest.approx(2.0, rel=0.2)
    assert summary.neighbours[200] / summary.neighbours[50] == pytest.approx(1.0, rel=0.2)
    lines = scale._contacts_section(summary.reset_index())
    assert lines[0] == "### Contacts" and "Duration times k stays within 10 %" in lines[-2]
