"""The DuckDB store: one schema, atomic runs, a clear error when the file is busy."""

from __future__ import annotations

import subprocess
import sys
import time

import duckdb
import pyarrow as pa
import pytest

from abm import cli
from abm.config import default_config
from abm.simulation import run
from abm.store import Store, StoreBusyError, schema_columns


def test_records_write_exactly_the_columns_of_the_schema(tmp_path):
    """Every table a run writes is in the schema with a subset of its columns, and
    together the games and options write every column of every table."""
    schema = schema_columns()
    base = default_config().replace(t_max=600.0, record_trajectories=True, record_contacts=True)
    changing = dict(sources=[[-2.5, 0.0, 0.3], [2.5, 0.0, 0.3], [0.0, 2.5, 0.3]],
                    source_capacity=50.0, failure_fraction=0.1, failure_at=300.0)
    results = [run(base, 0), run(base.replace(game="spatial", p_s=0.002), 0),
               run(base.replace(game="category", p_s=0.002, p_sigma=0.0), 0),
               run(base.replace(game="spatial", p_s=0.002, **changing), 0)]
    written: dict[str, set[str]] = {}
    for result in results:
        for name, table in result.tables.items():
            assert name in schema, f"{name} is not in sql/schema.sql"
            assert set(table.column_names) <= {c for c, _ in schema[name]}, name
            written.setdefault(name, set()).update(table.column_names)
    assert set(written) == set(schema)
    for name, columns in schema.items():
        assert written[name] == {c for c, _ in columns}, name
    with Store(tmp_path / "s.duckdb") as store:
        for result in results:
            store.write_run(result.tables)
        assert store.query("SELECT count(*) AS n FROM runs").n[0] == 4
        n_seg = store.query("SELECT count(*) AS n FROM segments").n[0]
        assert n_seg == sum(r.tables["segments"].num_rows for r in results)


def test_a_run_is_written_whole_or_not_at_all(tmp_path):
    result = run(default_config().replace(t_max=600.0), 1)
    tables = dict(result.tables)
    tables["snapshots"] = tables["snapshots"].append_column("no_such_column", pa.array(
        [1] * tables["snapshots"].num_rows))
    with Store(tmp_path / "s.duckdb") as store:
        with pytest.raises(duckdb.Error):
            store.write_run(tables)
        for table in ("runs", "commitment_events", "snapshots"):
            assert store.query(f"SELECT count(*) AS n FROM {table}").n[0] == 0
        store.write_run(result.tables)  # the connection is usable afterwards
        assert store.finished_run_ids() == {result.run_id}


def test_runs_written_together_are_written_all_or_none(tmp_path):
    """``write_runs`` (a sweep's flush): one transaction for every run in it, so a bad run
    keeps the good ones out too."""
    good = [run(default_config().replace(t_max=600.0), seed) for seed in (1, 2)]
    bad = dict(good[1].tables)
    bad["snapshots"] = bad["snapshots"].append_column("no_such_column", pa.array(
        [1] * bad["snapshots"].num_rows))
    with Store(tmp_path / "s.duckdb") as store:
        with pytest.raises(duckdb.Error):
            store.write_runs([good[0].tables, bad])
        for table in ("runs", "commitment_events", "snapshots"):
            assert store.query(f"SELECT count(*) AS n FROM {table}").n[0] == 0
        store.write_runs([r.tables for r in good])
        assert store.finished_run_ids() == {r.run_id for r in good}
        assert store.query("SELECT count(*) AS n FROM snapshots").n[0] == sum(
            r.tables["snapshots"].num_rows for r in good)
        store.write_runs([good[0].tables])  # again: replaces it, as write_run does
        assert store.query("SELECT count(*) AS n FROM runs").n[0] == 2


def test_a_second_writer_gets_a_clear_error(tmp_path, monkeypatch):
    monkeypatch.setenv("ABM_BUSY_WAIT_S", "1")  # how long a connection waits for the holder
    db = tmp_path / "busy.duckdb"
    holder = subprocess.Popen(
        [sys.executable, "-c",
         "import duckdb, sys, time; c = duckdb.connect(sys.argv[1]); print('ready', flush=True);"
         " time.sleep(60)", str(db)],
        stdout=subprocess.PIPE, text=True,
    )
    try:
        assert holder.stdout.readline().strip() == "ready"
        started = time.monotonic()
        with pytest.raises(StoreBusyError, match="in use by another process.*after waiting 1 s"):
            Store(db)
        assert 0.9 < time.monotonic() - started < 5
        with pytest.raises(StoreBusyError, match="in use by another process"):
            Store(db, read_only=True).query("SELECT 1")
        code = cli.main(["run", "configs/demo.yaml", "--db", str(db), "--quiet",
                         "--seeds", "1", "--set", "t_max=300"])
        assert code == 2
    finally:
        holder.kill()
        holder.wait()
    time.sleep(0.1)
    with Store(db) as store:  # the holder is gone: the file is fine
        assert store.query("SELECT count(*) AS n FROM runs").n[0] == 0


def test_an_older_file_gains_the_new_columns(tmp_path):
    db = tmp_path / "old.duckdb"
    con = duckdb.connect(str(db))  # a legacy project file: its runs table identifies it
    con.execute("CREATE TABLE runs (run_id VARCHAR, experiment VARCHAR, seed BIGINT, "
                "status VARCHAR, config_json VARCHAR)")
    con.execute("CREATE TABLE snapshots (run_id VARCHAR, t DOUBLE)")
    con.close()
    with Store(db) as store:
        cols = set(store.query("SELECT column_name FROM duckdb_columns() "
                               "WHERE table_name = 'snapshots'").column_name)
        assert store.query("SELECT version FROM abm_schema").version.tolist() == [2]
    assert {"n_a", "n_b", "n_u"} <= cols


def test_ctrl_c_in_the_middle_of_a_write_waits_for_the_commit(tmp_path, monkeypatch):
    """SIGINT while a run's transaction is written: the run is committed whole, then the
    interrupt is raised as KeyboardInterrupt (never DuckDB's 'Query interrupted')."""
    import os
    import signal

    result = run(default_config().replace(t_max=600.0), 2)
    real_insert = Store._insert

    def interrupted_insert(self, con, tables, run_ids):
        os.kill(os.getpid(), signal.SIGINT)  # Ctrl-C arrives mid-transaction
        time.sleep(0.05)
        real_insert(self, con, tables, run_ids)

    monkeypatch.setattr(Store, "_insert", interrupted_insert)
    with Store(tmp_path / "i.duckdb") as store:
        with pytest.raises(KeyboardInterrupt):
            store.write_run(result.tables)
        assert store.finished_run_ids() == {result.run_id}
        assert store.query("SELECT count(*) AS n FROM snapshots").n[0] == \
            result.tables["snapshots"].num_rows


def test_an_interrupted_sweep_keeps_what_it_wrote(tmp_path, monkeypatch):
    import os
    import signal

    from abm import sweep as sweep_mod
    from abm.config import build_experiment
    from abm.sweep import sweep

    specs = build_experiment({"experiment": "i", "t_max": 300.0}, "i", seeds=3).run_specs()
    real_insert = Store._insert
    calls = []

    def interrupted_insert(self, con, tables, run_ids):
        calls.append(run_ids)
        if len(calls) == 1:
            os.kill(os.getpid(), signal.SIGINT)
        real_insert(self, con, tables, run_ids)

    monkeypatch.setattr(Store, "_insert", interrupted_insert)
    monkeypatch.setattr(sweep_mod, "FLUSH_EVERY_S", 0.0)  # one opening per run
    report = sweep(specs, tmp_path / "i.duckdb", progress=False)
    assert report.interrupted and report.done == 1
    with Store(tmp_path / "i.duckdb", read_only=True) as store:
        assert store.query("SELECT count(*) AS n FROM runs").n[0] == 1
        assert store.query("SELECT status, done FROM sweep_progress").values.tolist() == [
            ["interrupted", 1]]
