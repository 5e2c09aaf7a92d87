"""Sweeps and reproducibility (docs/model.md §11): same (config, seed), same tables."""

from __future__ import annotations

from pathlib import Path

import pandas as pd
import pytest

from abm import sweep as sweep_mod
from abm.config import build_experiment, default_config
from abm.simulation import run
from abm.store import Store
from tests.conftest import VOLATILE, dump, sweep_writer

TABLES = ("runs", "commitment_events", "snapshots", "segments")


def experiment(seeds=4, **extra):
    data = {"experiment": "t", "t_max": 1500.0, "record_trajectories": True,
            "grid": {"p_sigma": [0.7, 0.1]}, **extra}
    return build_experiment(data, "t", seeds=seeds)


def test_the_same_config_and_seed_give_identical_tables():
    cfg = default_config().replace(t_max=2000.0, record_trajectories=True)
    a, b = run(cfg, 3), run(cfg, 3)
    for name in a.tables:
        left = a.tables[name].drop_columns(list(VOLATILE)) if name == "runs" else a.tables[name]
        right = b.tables[name].drop_columns(list(VOLATILE)) if name == "runs" else b.tables[name]
        assert left.equals(right), name
    c = run(cfg, 4)
    assert not a.tables["commitment_events"].equals(c.tables["commitment_events"])


def test_one_or_two_workers_and_any_run_order_give_identical_databases(tmp_path):
    specs = experiment().run_specs()
    sweep_mod.sweep(specs, tmp_path / "one.duckdb", workers=1, progress=False)
    sweep_mod.sweep(list(reversed(specs)), tmp_path / "two.duckdb", workers=2, progress=False)
    one, two = dump(tmp_path / "one.duckdb", TABLES), dump(tmp_path / "two.duckdb", TABLES)
    for table in TABLES:
        pd.testing.assert_frame_equal(one[table], two[table], check_exact=True)
    assert len(one["runs"]) == 8


def test_a_rerun_skips_finished_runs_and_resumes_the_rest(tmp_path):
    db = tmp_path / "r.duckdb"
    specs = experiment().run_specs()
    first = sweep_mod.sweep(specs[:3], db, progress=False)
    assert (first.done, first.skipped) == (3, 0)
    second = sweep_mod.sweep(specs, db, progress=False)
    assert (second.done, second.skipped) == (5, 3)
    sweep_mod.sweep(specs, tmp_path / "whole.duckdb", progress=False)
    resumed, whole = dump(db, TABLES), dump(tmp_path / "whole.duckdb", TABLES)
    for table in TABLES:
        pd.testing.assert_frame_equal(resumed[table], whole[table], check_exact=True)


def test_a_failing_run_is_recorded_with_its_error_and_retried_later(tmp_path, monkeypatch):
    db = tmp_path / "f.duckdb"
    specs = experiment(seeds=2, record_trajectories=False).run_specs()
    real_run = sweep_mod.run

    def flaky(config, seed, experiment, swept):
        if seed == 1 and config.p_sigma == 0.1:
            raise RuntimeError("boom in the middle of a run")
        return real_run(config, seed, experiment, swept)

    monkeypatch.setattr(sweep_mod, "run", flaky)
    report = sweep_mod.sweep(specs, db, progress=False)
    assert (report.done, report.failed) == (3, 1)
    with Store(db, read_only=True) as store:
        failed = store.query("SELECT * FROM runs WHERE status = 'failed'")
        assert len(failed) == 1
        assert "RuntimeError: boom in the middle of a run" in failed.error[0]
        assert failed.p_sigma[0] == 0.1 and failed.seed[0] == 1
        events = store.query(
            "SELECT count(*) AS n FROM commitment_events WHERE run_id = ?", [failed.run_id[0]])
        assert events.n[0] == 0
    monkeypatch.setattr(sweep_mod, "run", real_run)
    again = sweep_mod.sweep(specs, db, progress=False)
    assert (again.done, again.skipped, again.failed) == (1, 3, 0)
    with Store(db, read_only=True) as store:
        assert store.query("SELECT count(*) AS n FROM runs WHERE status = 'ok'").n[0] == 4
        assert store.query("SELECT count(*) AS n FROM runs").n[0] == 4


@pytest.mark.parametrize("bad_seed_list", [[-1]])
def test_seeds_must_be_non_negative(bad_seed_list):
    from abm.config import ConfigError

    with pytest.raises(ConfigError):
        build_experiment({}, "x", seeds=bad_seed_list)


def test_runs_of_a_changed_config_are_reported_and_replaced_on_request(tmp_path):
    db = tmp_path / "c.duckdb"
    old = build_experiment({"experiment": "e", "t_max": 300.0}, "e", seeds=2).run_specs()
    new = build_experiment({"experiment": "e", "t_max": 400.0}, "e", seeds=2).run_specs()
    sweep_mod.sweep(old, db, progress=False)
    kept = sweep_mod.sweep(new, db, progress=False)
    assert kept.stale == 2 and not kept.replaced
    with Store(db, read_only=True) as store:
        assert store.query("SELECT count(*) AS n FROM runs").n[0] == 4
    replaced = sweep_mod.sweep(new, db, progress=False, replace=True)
    assert replaced.stale == 2 and replaced.replaced and replaced.skipped == 2
    with Store(db, read_only=True) as store:
        assert set(store.query("SELECT t_max FROM runs").t_max) == {400.0}
        assert store.query("SELECT count(*) AS n FROM snapshots WHERE t > 300").n[0] > 0


def test_runs_made_by_another_engine_version_are_flagged_and_replaced(tmp_path):
    import duckdb

    from abm import CODE_VERSION

    db = tmp_path / "v.duckdb"
    specs = build_experiment({"experiment": "v", "t_max": 300.0}, "v", seeds=3).run_specs()
    sweep_mod.sweep(specs, db, progress=False)
    with Store(db, read_only=True) as store:
        assert set(store.query("SELECT code_version FROM runs").code_version) == {CODE_VERSION}
    con = duckdb.connect(str(db))
    con.execute("UPDATE runs SET code_version = 'older' WHERE seed = 1")
    con.close()
    kept = sweep_mod.sweep(specs, db, progress=False)
    assert (kept.stale, kept.skipped, kept.done) == (1, 3, 0)  # never simulated twice
    redone = sweep_mod.sweep(specs, db, progress=False, replace=True)
    assert (redone.stale, redone.skipped, redone.done) == (1, 2, 1)
    with Store(db, read_only=True) as store:
        assert set(store.query("SELECT code_version FROM runs").code_version) == {CODE_VERSION}


def test_the_engine_fingerprint_follows_the_engine_modules_only(tmp_path):
    import shutil

    import abm
    from abm import _fingerprint

    root = tmp_path / "abm"
    shutil.copytree(Path(abm.__file__).parent, root, ignore=shutil.ignore_patterns("__pycache__"))
    base = _fingerprint(root)
    assert base == abm.CODE_VERSION
    for name in ("cli.py", "bench.py", "sweep.py", "store.py"):
        (root / name).write_text((root / name).read_text() + "\n# a comment\n")
    assert _fingerprint(root) == base
    for name in ("behaviour.py", "games/naming.py"):
        # a comment, a docstring or a reformatting of an engine module keeps stored runs valid
        source = (root / name).read_text()
        (root / name).write_text(source.replace('"""', '"""Reworded. ', 1)
                                 .replace("\n\n", "\n\n# a comment\n", 3) + "\n\n\n")
        assert _fingerprint(root) == base
        # code does not
        (root / name).write_text(source + "\nX_CHANGED = 1\n")
        assert _fingerprint(root) != base
        (root / name).write_text(source)


def test_the_writer_keeps_the_file_between_commits_until_a_reader_asks(tmp_path, monkeypatch):
    """The driver keeps the database open from one commit to the next (closing it
    checkpoints it), and lets it go when a reader touches the sweep's lock file, as
    ``abm.store.connect`` does while it waits, or after a commit period without runs."""
    import os
    import subprocess
    import sys
    import time

    db = tmp_path / "w.duckdb"
    lock = sweep_mod.SweepLock(db).path  # (what a sweep holds while it runs)
    lock.write_text("")
    Store(db).close()  # (the sweep prepares the file before its writer starts)
    monkeypatch.setattr(sweep_mod, "FLUSH_EVERY_S", 60.0)
    result = run(default_config().replace(t_max=300.0), 1)

    def reader_opens() -> bool:  # another process, as a notebook would be
        code = ("import duckdb, sys\ntry:\n    duckdb.connect(sys.argv[1], read_only=True)\n"
                "except duckdb.IOException:\n    sys.exit(1)\n")
        return subprocess.run([sys.executable, "-c", code, str(db)]).returncode == 0

    with sweep_writer(db, 2) as writer:
        writer.add(result.tables)
        assert writer.flush(wait_s=5.0)
        assert writer.holding and writer.report.done == 1
        writer.tick()  # nobody asked, and the commit period has not passed
        assert writer.holding and not reader_opens()
        before = lock.stat().st_mtime_ns
        time.sleep(0.01)
        busy = subprocess.run(  # a reader that waits 0.3 s asks for the file meanwhile
            [sys.executable, "-m", "abm.cli", "query", str(db), "-e", "SELECT 1"],
            cwd=Path(__file__).parents[1], capture_output=True, text=True,
            env={**os.environ, "ABM_BUSY_WAIT_S": "0.3"})
        assert busy.returncode == 2 and "in use by another process" in busy.stderr
        assert lock.stat().st_mtime_ns != before
        before = lock.stat().st_mtime_ns
        time.sleep(0.01)
        served = subprocess.run(  # abm serve's reads ask too
            [sys.executable, "-c", "import sys\nfrom analysis.serve import read_only\n"
             "try:\n    with read_only(sys.argv[1], retry_s=0.3):\n        pass\n"
             "except Exception as exc:\n    sys.exit(type(exc).__name__)\n", str(db)],
            cwd=Path(__file__).parents[1], capture_output=True, text=True)
        assert served.stderr.strip() == "DatabaseBusyError"
        assert lock.stat().st_mtime_ns != before
        writer.next_look = 0.0
        writer.tick()
        assert not writer.holding and reader_opens()
        writer.add(run(default_config().replace(t_max=300.0), 2).tables)
        assert writer.flush(wait_s=5.0) and writer.holding
        writer.next_try = 0.0  # a commit period without a finished run
        writer.tick()
        assert not writer.holding and reader_opens()
        writer.add(result.tables)
        assert writer.flush(wait_s=5.0, final=True) and not writer.holding  # the last one
    with Store(db, read_only=True) as store:
        assert store.query("SELECT count(*) AS n FROM runs").n[0] == 2
