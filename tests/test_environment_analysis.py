"""analysis/environment.py: its replays and measures against the simulation's own state
and independent computations, and the generated document."""

from __future__ import annotations

import numpy as np
import pytest

from abm.config import load_experiment, packaged_config
from abm.simulation import Simulation, result_of
from abm.store import Store
from abm.sweep import sweep
from analysis import environment as env


def test_category_holders_replay_the_games_own_categories(tmp_path):
    exp = load_experiment(packaged_config("environment/removal_category.yaml"),
                          [("t_max", 9000.0), ("n_robots", 20)], seeds=1)
    sim = Simulation(exp.base, 3)
    sim.run()
    with Store(tmp_path / "c.duckdb") as store:
        store.write_run(result_of(sim, exp.name).tables)
    with Store(tmp_path / "c.duckdb", read_only=True) as store:
        held = env.category_holders(store, exp.name, "B", [7999.0, sim.t_end])
        held_a = env.category_holders(store, exp.name, "A", [sim.t_end])
    truth_b = sum(any(c.source == 2 for c in cats) for cats in sim.game.cats)
    truth_a = sum(any(c.source == 1 for c in cats) for cats in sim.game.cats)
    assert held.holders.iloc[-1] == truth_b and held_a.holders.iloc[0] == truth_a
    assert held.holders.iloc[0] > 0  # B was named before it vanished


@pytest.fixture(scope="module")
def small(tmp_path_factory):
    db = tmp_path_factory.mktemp("env") / "e.duckdb"
    short = [("t_max", 5000.0)]
    specs = []
    for name, extra in (("removal", short), ("removal_control", short), ("appearance", short),
                        ("depletion", short),
                        ("robustness", [("t_max", 3000.0)]),
                        ("robustness_failures", [("t_max", 3000.0)])):
        exp = load_experiment(packaged_config(f"environment/{name}.yaml"), extra, seeds=3)
        specs += exp.run_specs()
    sweep(specs, db, workers=2, progress=False)
    return db


def test_the_time_to_forget_a_vanished_source_is_read_from_the_snapshots(small):
    with Store(small, read_only=True) as store:
        text, curves = env.removal(store)
        snap = store.query("SELECT s.run_id, s.t, s.n_words_b, r.game FROM snapshots s "
                           "JOIN runs r USING (run_id) WHERE r.experiment = 'env_removal'")
    t1 = 1500.0
    for game, g in snap.groupby("game"):
        named = forgot = 0
        for _, s in g.groupby("run_id"):
            if s[s.t <= t1].iloc[-1].n_words_b > 0:
                named += 1
                forgot += bool(((s.t >= t1) & (s.n_words_b == 0)).any())
        row = next(line for line in text.splitlines()
                   if line.startswith(f"| {game} | 3 | B removed |"))
        cells = row.split(" | ")
        assert cells[3].startswith(f"{round(100 * named / 3)} %")
        if named:
            assert cells[4].startswith(f"{round(100 * forgot / named)} %")
    assert set(curves.game) == {"classic", "spatial"} and (curves.since.min() < 0)
    assert set(curves.B) == {"B removed", "B kept (control)"}


def test_robustness_rows_follow_each_factor_with_the_common_baseline(small):
    with Store(small, read_only=True) as store:
        table = env.robustness(store)
        runs = store.query("SELECT * FROM runs WHERE experiment = 'env_failures'")
    loss = table[table.factor == "message_loss"]
    assert list(loss.level) == [0.0, 0.2, 0.4, 0.6, 0.8] and (loss.runs == 3).all()
    fail = table[table.factor == "failure_fraction"]
    assert list(fail.level) == [0.0, 0.1, 0.2, 0.4]  # level 0: the message_loss = 0 runs
    converged = runs[runs.failure_fraction == 0.4].converged.sum()
    row = fail[fail.level == 0.4].iloc[0]
    assert row.converged.startswith(f"{round(100 * converged / 3)} %")
    assert all(0 <= iv.lo <= iv.estimate <= iv.hi <= 1 for iv in table.oo if iv.n)


def test_the_document_is_written_with_its_figures(small, tmp_path):
    with Store(small, read_only=True) as store:
        path = env.write(store, tmp_path / "results_environment.md",
                         tmp_path / "figures" / "environment")
    text = path.read_text()
    for heading in ("## 1. A source vanishes", "## 2. A source appears",
                    "## 3. Sources that deplete", "## 4. Lost messages"):
        assert heading in text
    for name in ("removal", "depletion", "robustness"):
        assert (tmp_path / "figures" / "environment" / f"{name}.png").is_file()
        assert f"figures/environment/{name}.png" in text
    assert not np.any([line.strip() == "| nan |" for line in text.splitlines()])
