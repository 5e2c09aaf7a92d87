"""Statistics of whole runs against docs/model.md's calibration table (fixed seeds).

The reference (docs/model.md §4, 40 seeds, default setting) gives, as P_O / P_X / P_U means:
strong 33.0 / 6.2 / 10.8 at 2000 s and 40/40 at consensus by 12000 s; weak
30.6 / 15.8 / 3.7 at 2000 s with 34/40 split, 25/40 split at 6000 s. The bounds below
are several standard errors wide for 20 seeds, and far from what a model without
cross-inhibition, without recruitment or with communication outside the nest gives.
"""

from __future__ import annotations

import pytest

from abm.config import build_experiment
from abm.store import Store, read_sql_file
from abm.sweep import sweep


@pytest.fixture(scope="module")
def calibration(tmp_path_factory):
    db = tmp_path_factory.mktemp("calib") / "nss.duckdb"
    exp = build_experiment({"experiment": "calib", "grid": {"p_sigma": [0.7, 0.1]}}, "calib",
                           seeds=20)
    report = sweep(exp.run_specs(), db, workers=2, progress=False)
    assert report.done == 40
    with Store(db, read_only=True) as store:
        table = store.query(read_sql_file("nss_calibration.sql"), {"times": [2000, 6000, 12000]})
    return {(row.p_sigma, row.t): row for row in table.itertuples()}


def test_strong_cross_inhibition_reaches_consensus(calibration):
    early, late = calibration[(0.7, 2000.0)], calibration[(0.7, 12000.0)]
    assert 25.0 <= early.p_o <= 38.0 and 3.0 <= early.p_x <= 12.0 and 6.0 <= early.p_u <= 16.0
    assert late.consensus >= 18
    assert 2000 <= late.median_t_96pct <= 6000 and late.censored_96pct <= 2


def test_weak_cross_inhibition_stays_split_along_the_diagonal(calibration):
    early, mid = calibration[(0.1, 2000.0)], calibration[(0.1, 6000.0)]
    assert 25.0 <= early.p_o <= 36.0 and 12.0 <= early.p_x <= 20.0 and early.p_u <= 6.0
    assert early.split >= 15 and mid.split >= 8
    assert mid.p_u <= 5.0  # few uncommitted: the runs lie near the diagonal
    assert mid.consensus <= 2


@pytest.mark.parametrize("enabled", [True, False])
def test_a_run_pauses_the_cycle_collector_and_makes_almost_no_cycles(enabled):
    # abm.simulation.collector_paused: the collector is off while the engine runs and as
    # before afterwards; that is safe only because a run (here one with collision
    # avoidance, whose manoeuvres interrupt processes, and failures) leaves at most a few
    # hundred objects in reference cycles, however long it runs
    import gc

    from abm.config import default_config
    from abm.simulation import Simulation, run

    cfg = default_config().replace(game="spatial", p_s=0.002, avoidance=True, t_max=600.0,
                                   failure_fraction=0.2, failure_at=400.0)
    was = gc.isenabled()
    gc.collect()
    try:
        gc.enable() if enabled else gc.disable()
        run(cfg, 3)
        assert gc.isenabled() is enabled
        gc.disable()
        gc.collect()
        sim = Simulation(cfg, 3)
        sim.run()
        assert sim.avoidance.events > 1000 and sim.speaking.log  # much happened
        assert gc.collect() < 1000
    finally:
        gc.enable() if was else gc.disable()
