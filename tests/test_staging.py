"""Staged runs (abm.staging): kept on disk from arrival, committed together, never lost."""

from __future__ import annotations

import time

import pandas as pd
import pytest

from abm import sweep as sweep_mod
from abm.config import build_experiment, default_config
from abm.simulation import run
from abm.staging import Staging, staging_folder
from abm.store import Store
from tests.conftest import dump, sweep_writer

TABLES = ("runs", "commitment_events", "snapshots", "games", "words", "word_events",
          "messages", "categories")


@pytest.fixture(scope="module")
def three_runs():
    cfg = default_config().replace(t_max=600.0)
    return [run(cfg.replace(game=game), seed).tables
            for game, seed in (("spatial", 1), ("classic", 2), ("category", 3))]


def test_a_staged_run_reads_back_as_it_was(tmp_path, three_runs):
    staging = Staging(tmp_path / "s.duckdb")
    for tables in three_runs:
        path = staging.put(tables)
        assert path.parent == staging_folder(tmp_path / "s.duckdb")
        back = staging.load(path)
        assert back.keys() == tables.keys()
        for name, table in tables.items():
            assert back[name].equals(table), name  # types (dictionaries too) and values
    assert [p.name for p in staging.left()] == sorted(
        t["runs"].column("run_id")[0].as_py() for t in three_runs)


def test_half_written_and_unreadable_staged_runs_are_dropped(tmp_path, three_runs, capsys):
    staging = Staging(tmp_path / "s.duckdb")
    good, cut = (staging.put(t) for t in three_runs[:2])
    (staging.root / ".part-abc.1").mkdir()  # a driver killed while it wrote a run
    games = cut / "games.arrow"
    games.write_bytes(games.read_bytes()[: games.stat().st_size // 2])  # cut short
    assert staging.left() == sorted([good, cut])
    assert (staging.root / ".part-abc.1").exists()  # (it may be a running sweep's)
    assert staging.left(clean=True) == sorted([good, cut])  # (the sweep's, under its lock)
    assert not (staging.root / ".part-abc.1").exists()
    assert staging.load(cut) is None and not cut.exists()
    assert "cannot be read" in capsys.readouterr().err
    assert staging.load(good) is not None
    staging.drop([good])
    assert not staging.root.exists()  # the folder goes with its last run


def test_runs_written_together_are_the_runs_written_one_by_one(tmp_path, three_runs):
    with Store(tmp_path / "one.duckdb") as store:
        for tables in three_runs:
            store.write_run(tables)
    with Store(tmp_path / "all.duckdb") as store:
        store.write_runs(three_runs)  # one insert a table, across games with other columns
        store.write_runs(three_runs[1:])  # written again: replaced, not doubled
    a, b = dump(tmp_path / "one.duckdb", TABLES), dump(tmp_path / "all.duckdb", TABLES)
    assert len(a["runs"]) == 3
    for table in TABLES:
        pd.testing.assert_frame_equal(a[table], b[table], check_exact=True)


def test_the_writer_stages_at_once_and_commits_by_rows_or_age(tmp_path, monkeypatch,
                                                              three_runs):
    db = tmp_path / "w.duckdb"
    Store(db).close()
    monkeypatch.setattr(sweep_mod, "FLUSH_EVERY_S", 60.0)
    with sweep_writer(db, 3) as writer:
        writer.add(three_runs[0])
        assert writer.report.done == 1 and len(Staging(db).left()) == 1  # kept, and counted
        assert not writer.due  # young, and few rows
        monkeypatch.setattr(sweep_mod, "FLUSH_ROWS", Staging.rows(three_runs[1]))
        writer.add(three_runs[1])
        assert writer.due  # enough rows wait
        assert writer.flush(wait_s=5.0)
        assert Staging(db).left() == [] and not writer.pending
        monkeypatch.setattr(sweep_mod, "FLUSH_ROWS", 10**9)
        monkeypatch.setattr(sweep_mod, "FLUSH_EVERY_S", 0.2)
        writer.add(three_runs[2])
        assert not writer.due
        time.sleep(0.25)
        assert writer.due  # the first staged run waited a commit period
        assert writer.flush(wait_s=5.0, final=True)
    with Store(db, read_only=True) as store:
        assert store.query("SELECT count(*) AS n FROM runs").n[0] == 3


def test_a_reader_that_asks_gets_the_staged_runs(tmp_path, monkeypatch, three_runs):
    db = tmp_path / "r.duckdb"
    lock = sweep_mod.SweepLock(db).path
    lock.write_text("")
    Store(db).close()
    monkeypatch.setattr(sweep_mod, "FLUSH_EVERY_S", 60.0)
    with sweep_writer(db, 2) as writer:
        writer.add(three_runs[0])
        assert writer.flush(wait_s=5.0) and writer.holding
        writer.add(three_runs[1])  # staged; its commit is a minute away
        writer.tick()
        assert writer.holding and len(writer.pending) == 1  # nobody asked
        time.sleep(0.01)
        lock.touch()  # a reader waiting for the file (abm.store.connect)
        writer.next_look = 0.0
        writer.tick()
        assert not writer.holding and not writer.pending  # committed, then let go
    with Store(db, read_only=True) as store:
        assert store.query("SELECT count(*) AS n FROM runs").n[0] == 2


def test_the_next_sweep_commits_what_a_killed_driver_had_staged(tmp_path):
    specs = build_experiment({"experiment": "k", "t_max": 600.0}, "k", seeds=3).run_specs()
    db = tmp_path / "k.duckdb"
    whole = tmp_path / "whole.duckdb"
    sweep(specs, whole, progress=False)
    # a driver that staged two runs and died before committing them
    staging = Staging(db)
    for spec in specs[:2]:
        staging.put(sweep_mod.simulate(spec))
    (staging.root / ".part-x.1").mkdir()
    look = sweep_mod.plan(specs, db)  # what --dry-run says: the staged runs are finished
    assert [s.run_id for s in look.todo] == [specs[2].run_id] and not db.exists()
    report = sweep(specs, db, progress=False)
    assert (report.recovered, report.skipped, report.done) == (2, 2, 1)
    assert not staging.root.exists()
    a, b = dump(db, TABLES), dump(whole, TABLES)
    for table in TABLES:
        pd.testing.assert_frame_equal(a[table], b[table], check_exact=True)


def sweep(specs, db, **kwargs):
    return sweep_mod.sweep(specs, db, **kwargs)


def test_runs_all_staged_by_a_killed_driver_are_committed_by_the_rerun(tmp_path):
    specs = build_experiment({"experiment": "a", "t_max": 300.0}, "a", seeds=2).run_specs()
    db = tmp_path / "a.duckdb"
    for spec in specs:  # every run finished and staged; the driver died before its commit
        Staging(db).put(sweep_mod.simulate(spec))
    assert sweep_mod.plan(specs, db).todo == []  # nothing to simulate ...
    report = sweep(specs, db, progress=False)
    assert (report.recovered, report.skipped, report.done) == (2, 2, 0)  # ... but to commit
    with Store(db, read_only=True) as store:
        assert store.finished_run_ids() == {s.run_id for s in specs}

