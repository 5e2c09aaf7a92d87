"""Shared fixtures: the default configuration and a few small recorded runs."""

from __future__ import annotations

import functools

import pytest

from abm.config import default_config
from abm.simulation import run


@pytest.fixture(scope="session")
def cfg():
    return default_config()


@functools.cache
def recorded_run(seed: int = 0, **overrides):
    """A run with trajectories recorded, as pandas frames (cached across tests)."""
    config = default_config().replace(record_trajectories=True, **overrides)
    result = run(config, seed)
    return {name: table.to_pandas() for name, table in result.tables.items()}


@pytest.fixture(scope="session")
def small_paper_db(tmp_path_factory):
    """A few short runs of every experiment kind of the paper (foraging only, both naming
    games, locked populations with contacts, the category game), shared by the report,
    category-figure and observables tests."""
    from abm.config import build_experiment
    from abm.sweep import sweep

    path = tmp_path_factory.mktemp("paper") / "small.duckdb"
    experiments = [
        build_experiment({"experiment": "s_nss", "game": "none", "t_max": 12000.0,
                          "grid": {"p_sigma": [0.7, 0.1]}}, "s_nss", seeds=2),
        build_experiment({"experiment": "s_naming", "t_max": 4000.0, "grid": {
            "game": ["classic", "spatial"], "p_sigma": [0.7, 0.1], "p_s": [0.001, 0.002]}},
            "s_naming", seeds=2),
        build_experiment({"experiment": "s_locked", "t_max": 1500.0, "locked": "committed",
                          "record_contacts": True, "grid": {"locked_p": [3, 22]}},
                         "s_locked", seeds=1),
        build_experiment({"experiment": "s_exploring", "t_max": 1500.0, "locked": "exploring",
                          "record_contacts": True}, "s_exploring", seeds=1),
        build_experiment({"experiment": "s_cat", "game": "category", "p_sigma": 0.0,
                          "t_max": 5000.0, "grid": {"r0": [0.3, 0.4], "p_s": [0.001, 0.002]}},
                         "s_cat", seeds=2),
    ]
    specs = [spec for exp in experiments for spec in exp.run_specs()]
    report = sweep(specs, path, workers=2, progress=False)
    assert report.failed == 0
    return path
