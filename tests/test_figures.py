"""Every figure draws from a small database, from query results alone."""

from __future__ import annotations

import pytest

from abm.config import build_experiment
from abm.store import Store
from abm.sweep import sweep
from analysis.figures import FIGURES, draw
from analysis.figures.naming import class_table, origin_table, spread_table


@pytest.fixture(scope="module")
def db(tmp_path_factory):
    path = tmp_path_factory.mktemp("fig") / "fig.duckdb"
    exp = build_experiment({"experiment": "fig", "t_max": 4000.0, "grid": {
        "game": ["none", "classic", "spatial"], "p_sigma": [0.7, 0.1], "p_s": [0.001, 0.002]}},
        "fig", seeds=3)
    locked = build_experiment({"experiment": "fig_locked", "t_max": 1500.0, "locked": "committed",
                               "record_contacts": True, "grid": {"locked_p": [3, 10, 22, 40]}},
                              "fig_locked", seeds=1)
    exploring = build_experiment({"experiment": "fig_exploring", "t_max": 1500.0,
                                  "locked": "exploring", "record_contacts": True},
                                 "fig_exploring", seeds=1)
    sweep(exp.run_specs() + locked.run_specs() + exploring.run_specs(), path, workers=2,
          progress=False)
    return path


@pytest.mark.parametrize("name", ["nss_end", "cv", "cvSpread", "disco", "S1", "S2", "S3",
                                  "neigh", "xChange", "S4"])
def test_figure_draws_png_and_pdf(db, tmp_path, name):
    with Store(db, read_only=True) as store:
        paths = draw(name, store, tmp_path)
    pngs = [p for p in paths if p.suffix == ".png"]
    assert pngs and all(p.stat().st_size > 20_000 for p in pngs)
    assert all(p.with_suffix(".pdf").exists() for p in pngs)


def test_the_registry_names_every_figure_of_the_paper_sections_2_to_4():
    assert {"nss_end", "cv", "cvSpread", "disco", "S1", "S2", "S3", "neigh", "xChange",
            "S4"} <= set(FIGURES)


def test_figure_data_add_up(db):
    with Store(db, read_only=True) as store:
        classes = class_table(store)
        classified = store.query(
            "SELECT game, p_sigma, p_s, count(*) AS n FROM runs WHERE converged AND "
            "w_e IS NOT NULL GROUP BY ALL")
        spread = spread_table(store)
        origin = origin_table(store, step=100.0)
    merged = classes.merge(classified, on=["game", "p_sigma", "p_s"])
    assert (merged[["oo", "ox", "xo", "xx"]].sum(axis=1) == merged.n).all()
    assert spread.runs.sum() <= classified.n.sum()
    # fractions of robots with a first word never exceed 1 and never decrease
    total = origin.groupby(["game", "p_sigma", "p_s", "t"]).fraction.sum()
    assert total.max() <= 1.0 + 1e-12
    for _, series in total.groupby(level=[0, 1, 2]):
        assert (series.diff().dropna() >= -1e-12).all()


def test_neigh_draws_a_database_of_depth_visits_only(tmp_path):
    from analysis.figures.topology import neighbourhood_table

    path = tmp_path / "depth.duckdb"
    exp = build_experiment({"experiment": "depth", "t_max": 1200.0, "locked": "committed",
                            "visit": "depth", "record_contacts": True,
                            "grid": {"locked_p": [3, 22]}}, "depth", seeds=1)
    sweep(exp.run_specs(), path, workers=1, progress=False)
    with Store(path, read_only=True) as store:
        assert set(neighbourhood_table(store).visit) == {"depth"}
        with pytest.raises(ValueError, match="visit = uniform"):
            neighbourhood_table(store, visit="uniform")
        paths = draw("neigh", store, tmp_path)
    assert any(p.suffix == ".png" and p.stat().st_size > 20_000 for p in paths)
