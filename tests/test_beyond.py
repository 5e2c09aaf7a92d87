"""analysis/beyond.py: the statistics of docs/model.md §15.3, and a generated page whose
numbers are the database's."""

from __future__ import annotations

import re

import numpy as np
import pytest

from abm.config import (
    build_experiment,
    load_defaults,
    load_experiment,
    make_config,
    packaged_config,
)
from abm.store import Store
from abm.sweep import plan, sweep
from analysis import beyond


def test_speed_up_is_the_ratio_of_medians_with_a_paired_interval():
    rng = np.random.default_rng(0)
    plain = rng.uniform(1000, 3000, 40)
    s = beyond.speed_up(plain, plain / 2.0, rng)
    assert s.ratio == pytest.approx(2.0) and (s.low, s.high) == pytest.approx((2.0, 2.0))
    assert (s.faster, s.slower) == (40, 0) and s.sign_p < 1e-10
    # unpaired noise: the interval covers the true ratio 1 and is not degenerate
    s = beyond.speed_up(rng.uniform(1000, 3000, 40), rng.uniform(1000, 3000, 40), rng)
    assert s.low < 1.0 < s.high and s.high - s.low > 0.1


def test_a_censored_run_sorts_last_and_a_median_stays_exact_below_half_censored():
    values = np.array([5.0, 1.0, np.inf, 3.0, 2.0])
    assert beyond.median(values) == 3.0  # the same as with any value above 5 for the inf
    assert beyond.median(np.array([1.0, np.inf, np.inf])) == np.inf
    s = beyond.speed_up(np.array([1.0, 2.0, 3.0]), np.array([np.inf, np.inf, 3.0]),
                        np.random.default_rng(1))
    assert s.ratio == 0.0 and (s.faster, s.slower) == (0, 2)


def test_class_shares_are_weight_sums_over_classified_runs():
    w = np.array([[1, 0, 0, 0], [0, 0.5, 0.5, 0], [np.nan] * 4, [0, 0, 0, 1]], dtype=float)
    assert beyond.class_shares(w) == pytest.approx([1 / 3, 1 / 6, 1 / 6, 1 / 3])
    derived = beyond._with_derived(beyond.class_shares(w))
    assert derived[4:] == pytest.approx([1 / 2, 1 / 3])  # first O, complete


PAPER_VARIANTS = ("plain", "frequency", "quorum")


def test_the_scaled_configs_are_the_paper_files_at_n_1000_on_the_scaled_arena():
    seeds = set()
    for variant in PAPER_VARIANTS:
        scaled = load_experiment(packaged_config(f"beyond/scaled/{variant}_n1000.yaml"))
        paper = load_experiment(packaged_config(f"beyond/{variant}.yaml"))
        assert scaled.name == f"{paper.name}_n1000"
        assert beyond.variant_of(scaled.name) == paper.name
        assert "Seeds: 20" in scaled.description and len(scaled.seeds) == 20
        assert set(scaled.seeds) <= set(paper.seeds)  # the first seeds of the N = 50 files
        seeds.add(scaled.seeds)
        assert scaled.grid == paper.grid
        for a, b in zip(scaled.conditions(), paper.conditions(), strict=True):
            assert (a.n_robots, a.arena_scale, a.t_max, a.stop_at_convergence) == (
                1000, "density", 12000.0, True)
            assert a.replace(n_robots=50, arena_scale="none") == b  # nothing else differs
    assert len(seeds) == 1  # the same seeds for every variant (common random numbers)


@pytest.fixture(scope="module")
def standin(tmp_path_factory):
    """A tiny stand-in for results/beyond/language.duckdb: the plain game and frequency-
    biased speaking, 3 seeds, at N = 50 on the paper's arena and at N = 20 on the scaled
    arena (experiments ``beyond_X_n20``, as ``configs/beyond/scaled/`` names them)."""
    tmp = tmp_path_factory.mktemp("beyond")
    db = tmp / "beyond.duckdb"
    specs = []
    for name, options in (("beyond_plain", {}),
                          ("beyond_frequency", {"speaker_choice": "frequency"})):
        for suffix, swarm in (("", {}), ("_n20", {"n_robots": 20, "arena_scale": "density"})):
            exp = build_experiment({"experiment": name + suffix, "game": "classic",
                                    "p_s": 0.002, "t_max": 6000, **swarm, **options},
                                   name + suffix, seeds=3)
            specs += exp.run_specs()
    sweep(specs, db, workers=1, progress=False)
    figures, page = tmp / "figures", tmp / "page.md"
    written = beyond.write(db, figures, page)
    return db, figures, page, written


SCALED = "## N = 20 on the scaled arena"


def _sections(text: str) -> tuple[str, str, str]:
    """The paper swarm's part, the scaled swarm's part and the rest of the page."""
    paper, rest = text.split(f"\n{SCALED}\n")
    scaled, after = rest.split("\n## The speed-up against the swarm\n")
    return paper, scaled, after


def _truth(db, n_robots: int):
    with Store(db, read_only=True) as store:
        return store.query(
            "SELECT experiment, count(*) n, count(*) FILTER (converged) c, "
            "median(t_conv) FILTER (converged) t, "
            "(SELECT median(g) FROM (SELECT count(*) g FROM games WHERE games.run_id IN "
            " (SELECT run_id FROM runs r2 WHERE r2.experiment = runs.experiment) "
            " GROUP BY run_id)) games "
            "FROM runs WHERE n_robots = $n GROUP BY experiment", {"n": n_robots})


def _check_table(section: str, truth) -> None:
    assert (truth.c == truth.n).all()  # all converged: plain medians
    for row in truth.itertuples():
        lab = beyond.label(beyond.variant_of(row.experiment))
        line = next(ln for ln in section.splitlines()
                    if re.match(rf"\| classic \| strong \| {re.escape(lab)} \|", ln))
        cells = [c.strip() for c in line.strip("|").split("|")]
        assert cells[3] == f"{row.c} / {row.n}"
        assert cells[4] == f"{row.t:.0f}" and cells[5] == f"{row.games:.0f}"
    plain = truth.set_index(truth.experiment.map(beyond.variant_of))
    ratio = plain.t["beyond_plain"] / plain.t["beyond_frequency"]
    assert f"| {ratio:.2f} (" in section  # the speed-up in time, from the same medians
    assert "frequency-biased speaking (exponent 1, no decay)" in section


def test_the_page_reports_the_databases_numbers(standin):
    db, _, page, written = standin
    assert {p.name for p in written} >= {"speedup.png", "convergence.png", "classes.png",
                                         "page.md"}
    paper, _, _ = _sections(page.read_text())
    assert "## Convergence" in paper and "N = 50 robots" in paper
    _check_table(paper, _truth(db, 50))


def test_the_scaled_swarm_gets_its_own_section_figures_and_comparison(standin):
    db, figures, page, written = standin
    assert {p.name for p in written} >= {"speedup_n20.png", "convergence_n20.png",
                                         "classes_n20.png", "speedup_by_n.png"}
    assert all((figures / p.name).exists() for p in written if p.suffix == ".png")
    paper, scaled, after = _sections(page.read_text())
    _check_table(scaled, _truth(db, 20))
    world = make_config({**load_defaults(), "n_robots": 20, "arena_scale": "density"}).world
    assert (f"N = 20 robots on the scaled arena (`arena_scale: density`, docs/model.md §1.1, "
            f"k = sqrt(N / 50) = {world.factor:.3g}): nest and sources of radius "
            f"{world.area_radius:.3g} m") in scaled
    assert "### Convergence" in scaled and "(figures/speedup_n20.png)" in scaled
    assert "(figures/speedup_n20.png)" not in paper
    # the N = 20 speed-up is against the N = 20 plain game, not the N = 50 one
    t20 = _truth(db, 20).set_index("experiment").t
    assert f"| {t20['beyond_plain_n20'] / t20['beyond_frequency_n20']:.2f} (" in scaled
    rows = [ln for ln in after.splitlines() if ln.startswith("| frequency |")]
    assert [ln.split("|")[2].strip() for ln in rows] == [
        "N = 50 on the paper's arena", "N = 20 on the scaled arena"]
    assert "## Not measured here" in after and "N = 20 on the scaled arena: the swarm" in after


def test_a_replace_of_the_paper_swarm_leaves_the_scaled_runs(standin):
    """``make beyond-language`` runs configs/beyond/*.yaml with --replace into the same
    database as ``make beyond-language-scaled``: the stale runs it deletes are those of its
    own experiments (here the stand-in's beyond_plain runs), never the _nN runs."""
    db = standin[0]
    look = plan(load_experiment(packaged_config("beyond/plain.yaml")).run_specs(), db,
                replace=True)
    with Store(db, read_only=True) as store:
        ids = store.query("SELECT run_id, experiment FROM runs")
    stale = set(ids.experiment[ids.run_id.isin(look.stale)])
    assert stale == {"beyond_plain"}
