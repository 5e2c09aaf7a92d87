"""Shared fixtures: the default configuration and a few small recorded runs; helpers for
the sweep and store tests."""

from __future__ import annotations

import contextlib
import functools
from collections.abc import Iterator
from pathlib import Path

import pandas as pd
import pytest

from abm.config import default_config
from abm.simulation import run


@pytest.fixture(scope="session")
def cfg():
    return default_config()


VOLATILE = ("wall_s", "started_at")  # when and how fast a run was made, not what it is


def dump(db: Path, tables: tuple[str, ...],
         volatile: tuple[str, ...] = VOLATILE) -> dict[str, pd.DataFrame]:
    """The tables of a database as frames in a canonical row order, without the volatile
    columns (two databases of the same runs dump equal)."""
    from abm.store import Store

    with Store(db, read_only=True) as store:
        out = {}
        for table in tables:
            df = store.query(f"SELECT * FROM {table}")
            df = df.drop(columns=[c for c in volatile if c in df.columns])
            out[table] = df.sort_values(list(df.columns)).reset_index(drop=True)
        return out


class Bar:
    """A progress bar that shows nothing (for a sweep's writer built by hand)."""

    def set_postfix(self, **_): pass

    def update(self, n): pass


@contextlib.contextmanager
def sweep_writer(db: Path, total: int) -> Iterator:
    """A sweep's writer on ``db`` (abm.sweep._Writer), its file let go at the end."""
    from abm import sweep as sweep_mod

    writer = sweep_mod._Writer(db, sweep_mod.SweepReport(db, total, 0, sweep_id="s"), "w",
                               Bar())
    try:
        yield writer
    finally:
        writer.release()
        writer.host.close()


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
