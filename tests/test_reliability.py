"""Sweeps under stress: killed mid-way, two writers, failing workers, Dask (issue: the whole
paper in one command)."""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest

from abm.config import build_experiment
from abm.staging import Staging
from abm.store import Store
from abm.sweep import sweep
from tests.conftest import dump

REPO = Path(__file__).resolve().parent.parent
TABLES = ("runs", "commitment_events", "snapshots", "games", "words", "word_events")


def write_config(path: Path, seeds: int = 12, t_max: float = 1500.0, extra: str = "") -> Path:
    path.write_text(
        "experiment: stress\n"
        f"seeds: {seeds}\n"
        "game: spatial\n"
        "p_s: 0.002\n"
        f"t_max: {t_max}\n"
        "grid:\n  p_sigma: [0.7, 0.1]\n" + extra
    )
    return path


def abm(*args: str, **kwargs) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "abm.cli", *args], cwd=REPO,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            start_new_session=True, **kwargs)


def wait_for_runs(proc: subprocess.Popen, total: int, at_least: int, timeout: float = 120):
    """Read the progress bar until it shows ``at_least`` finished runs."""
    seen = b""
    deadline = time.monotonic() + timeout
    pattern = re.compile(rb"(\d+)/%d" % total)
    while time.monotonic() < deadline:
        chunk = os.read(proc.stderr.fileno(), 4096)
        if not chunk:
            break
        seen += chunk
        counts = [int(m) for m in pattern.findall(seen)]
        if counts and max(counts) >= at_least:
            return max(counts)
    raise AssertionError(f"the sweep never reached {at_least} runs: {seen[-300:]!r}")


def test_a_killed_sweep_resumes_to_the_same_database(tmp_path):
    config = write_config(tmp_path / "stress.yaml")
    killed = tmp_path / "killed.duckdb"
    proc = abm("run", str(config), "--db", str(killed), "--workers", "2")
    done = wait_for_runs(proc, 24, at_least=4)
    os.killpg(proc.pid, signal.SIGKILL)  # the sweep and its workers, mid-run
    proc.wait()
    assert done < 24
    # every run the bar showed finished is kept, whole: committed, or staged beside
    committed = 0
    if killed.exists():
        with Store(killed, read_only=True) as store:
            committed = int(store.query("SELECT count(*) AS n FROM runs").n[0])
    staged = len(Staging(killed).left())
    partial = committed + staged
    assert partial >= done >= 4
    rerun = subprocess.run([sys.executable, "-m", "abm.cli", "run", str(config), "--db",
                            str(killed), "--workers", "2", "--quiet"], cwd=REPO,
                           capture_output=True, text=True)
    assert rerun.returncode == 0, rerun.stderr
    assert f"{partial} already in the database" in rerun.stdout
    if staged:
        assert f"{staged} runs staged by an earlier sweep that was killed" in rerun.stdout
    whole = tmp_path / "whole.duckdb"
    sweep(build_experiment({"experiment": "stress", "game": "spatial", "p_s": 0.002,
                            "t_max": 1500.0, "grid": {"p_sigma": [0.7, 0.1]}},
                           "stress", seeds=12).run_specs(), whole, workers=1, progress=False)
    a, b = dump(killed, TABLES), dump(whole, TABLES)
    assert len(a["runs"]) == 24 and a["runs"].run_id.is_unique
    for table in TABLES:
        pd.testing.assert_frame_equal(a[table], b[table], check_exact=True)


def test_a_second_sweep_on_the_same_database_gets_a_clear_error(tmp_path):
    config = write_config(tmp_path / "stress.yaml", seeds=30)
    db = tmp_path / "busy.duckdb"
    first = abm("run", str(config), "--db", str(db), "--workers", "1")
    try:
        wait_for_runs(first, 60, at_least=1)
        second = subprocess.run([sys.executable, "-m", "abm.cli", "run", str(config), "--db",
                                 str(db), "--quiet"], cwd=REPO, capture_output=True, text=True)
        assert second.returncode == 2
        assert "in use by another process" in second.stderr
        assert len(second.stderr.strip().splitlines()) == 1
    finally:
        os.killpg(first.pid, signal.SIGKILL)
        first.wait()
    with Store(db, read_only=True) as store:  # not corrupted; the finished run kept
        assert store.query("SELECT count(*) AS n FROM runs").n[0] + len(
            Staging(db).left()) >= 1


def test_a_run_that_raises_in_a_worker_is_recorded_as_failed(tmp_path):
    # with bodies kept apart, 50 robots cannot start in a square of side 0: the run raises
    bad = build_experiment({"experiment": "bad", "avoidance": True, "start_square": 0.0,
                            "t_max": 300.0}, "bad", seeds=1).run_specs()
    good = build_experiment({"experiment": "good", "t_max": 300.0}, "good", seeds=2).run_specs()
    db = tmp_path / "f.duckdb"
    report = sweep(good + bad, db, workers=2, progress=False)
    assert (report.done, report.failed) == (2, 1)
    with Store(db, read_only=True) as store:
        failed = store.query("SELECT * FROM runs WHERE status = 'failed'")
    assert failed.experiment.tolist() == ["bad"]
    assert "ValueError: start_square: too small to place the robots apart" in failed.error[0]


@pytest.mark.parametrize("workers,dask", [(1, None), (2, None), (2, "local")])
def test_results_are_identical_with_1_2_and_dask_workers(tmp_path, workers, dask):
    specs = build_experiment({"experiment": "same", "game": "classic", "p_s": 0.002,
                              "t_max": 1200.0, "grid": {"p_sigma": [0.7, 0.1]}},
                             "same", seeds=3).run_specs()
    reference = tmp_path / "ref.duckdb"
    sweep(specs, reference, workers=1, progress=False)
    db = tmp_path / "other.duckdb"
    report = sweep(list(reversed(specs)), db, workers=workers, dask=dask, progress=False)
    assert report.done == len(specs)
    a, b = dump(reference, TABLES), dump(db, TABLES)
    for table in TABLES:
        pd.testing.assert_frame_equal(a[table], b[table], check_exact=True)


# ---------------------------------------------------------------------------------------
# following a sweep while it writes; Ctrl-C; a killed driver
# ---------------------------------------------------------------------------------------
def test_a_sweep_can_be_queried_while_it_writes(tmp_path, capsys):
    from abm import cli

    # runs of 12000 s without a stop at convergence (most of a second each): the sweep
    # lasts several commits (one a second here; at most 5 s apart by default) and a
    # reader's rounds
    config = write_config(tmp_path / "stress.yaml", seeds=10, t_max=12000.0,
                          extra="stop_at_convergence: false\n")
    db = tmp_path / "live.duckdb"
    proc = abm("run", str(config), "--db", str(db), "--workers", "2", "--quiet",
               env={**os.environ, "ABM_FLUSH_EVERY_S": "1"})
    counts, statuses, reads = [], [], 0
    deadline = time.monotonic() + 300
    try:
        while proc.poll() is None and time.monotonic() < deadline:
            if not db.exists():
                time.sleep(0.05)
                continue
            store = Store(db, read_only=True)  # as the notebook does: a query at a time
            counts.append(int(store.query("SELECT count(*) AS n FROM runs").n[0]))
            progress = store.query("SELECT total, done, status FROM sweep_progress")
            statuses += list(zip(progress.status, progress.done, strict=True))
            assert cli.main(["query", str(db), "-e", "SELECT count(*) AS n FROM runs"]) == 0
            assert cli.main(["summary", str(db)]) == 0
            captured = capsys.readouterr()
            assert captured.err == ""
            reads += 1
            time.sleep(0.1)  # someone following a sweep, a few times a second
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
    assert proc.returncode == 0, proc.stderr.read()
    assert reads >= 5 and counts == sorted(counts)
    assert len({c for c in counts if 0 < c < 20}) >= 2, counts  # read between commits
    running = [done for status, done in statuses if status == "running"]
    assert running and running == sorted(running) and max(running) < 20  # progress, live
    with Store(db, read_only=True) as store:
        assert store.query("SELECT count(*) AS n FROM runs").n[0] == 20
        final = store.query("SELECT total, skipped, done, failed, status FROM sweep_progress")
    assert final.values.tolist() == [[20, 0, 20, 0, "done"]]


def test_a_reader_gets_a_busy_line_after_a_bounded_wait(tmp_path):
    db = tmp_path / "held.duckdb"
    sweep(build_experiment({"experiment": "h", "t_max": 300.0}, "h", seeds=1).run_specs(), db,
          progress=False)
    holder = subprocess.Popen(
        [sys.executable, "-c", "import duckdb, sys, time; c = duckdb.connect(sys.argv[1]); "
         "print('ready', flush=True); time.sleep(60)", str(db)],
        stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "ready"
        started = time.monotonic()
        proc = subprocess.run([sys.executable, "-m", "abm.cli", "query", str(db), "-e",
                               "SELECT 1"], cwd=REPO, capture_output=True, text=True,
                              env={**os.environ, "ABM_BUSY_WAIT_S": "2"})
        waited = time.monotonic() - started
    finally:
        holder.kill()
        holder.wait()
    assert proc.returncode == 2
    assert proc.stderr.strip().splitlines() == [proc.stderr.strip()]
    assert "in use by another process" in proc.stderr and "after waiting 2 s" in proc.stderr
    assert waited >= 2


def test_ctrl_c_while_runs_are_written_exits_130_with_the_resume_hint(tmp_path):
    config = tmp_path / "quick.yaml"  # many short runs: the driver is often mid-commit
    config.write_text("experiment: quick\nseeds: 200\nt_max: 250\nt_warmup: 50\n")
    db = tmp_path / "q.duckdb"
    written = []
    for attempt in range(2):
        proc = abm("run", str(config), "--db", str(db), "--workers", "2")
        wait_for_runs(proc, 200 - sum(written), at_least=3 + attempt)
        os.killpg(proc.pid, signal.SIGINT)  # what Ctrl-C in a terminal does
        out, err = proc.communicate(timeout=60)
        err = err.decode()
        assert proc.returncode == 130, err[-2000:]
        assert "Traceback" not in err and "Query interrupted" not in err
        assert "rerun the same command to resume" in err
        with Store(db, read_only=True) as store:
            n = int(store.query("SELECT count(*) AS n FROM runs").n[0])
            assert store.query("SELECT status FROM sweep_progress ORDER BY started_at DESC "
                               "LIMIT 1").status[0] == "interrupted"
        written.append(n - sum(written))
        assert f"{written[-1]} runs written" in out.decode()


KILLED_MID_SEND = """
import sys, time
from abm.sweep import PoolExecutor

if __name__ == "__main__":
    for _ in range(3):
        executor = PoolExecutor(2)
        executor.submit_all(bytes, [192 << 20] * 6)  # results far larger than a pipe holds
        executor.next_result(timeout=60)  # the workers are now sending one after the other
        time.sleep(0.05)
        executor.close(kill=True)
    print("closed", flush=True)
"""


def test_a_pool_killed_while_a_worker_sends_its_result_lets_the_driver_exit(tmp_path):
    # A worker terminated mid-send used to leave the pool's reader thread waiting for the
    # rest of the message, and the driver hung at exit (after Ctrl-C, its last line printed)
    script = tmp_path / "killed_mid_send.py"
    script.write_text(KILLED_MID_SEND)
    proc = subprocess.run([sys.executable, str(script)], capture_output=True, text=True,
                          cwd=REPO, timeout=60)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert proc.stdout.strip() == "closed"


def _descendants(pid: int) -> set[int]:
    children: dict[int, list[int]] = {}
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                ppid = int((entry / "stat").read_text().rsplit(")", 1)[1].split()[1])
            except (OSError, IndexError, ValueError):
                continue
            children.setdefault(ppid, []).append(int(entry.name))
    out, todo = set(), [pid]
    while todo:
        for child in children.get(todo.pop(), []):
            out.add(child)
            todo.append(child)
    return out


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
def test_killing_the_driver_alone_ends_its_workers(tmp_path):
    config = write_config(tmp_path / "stress.yaml", seeds=40)
    proc = abm("run", str(config), "--db", str(tmp_path / "k.duckdb"), "--workers", "2")
    wait_for_runs(proc, 80, at_least=2)
    helpers = _descendants(proc.pid)  # the pool's workers and the resource tracker
    assert len(helpers) >= 2, helpers
    os.kill(proc.pid, signal.SIGKILL)  # the driver only, as kill -9 PID does
    proc.wait()
    deadline = time.monotonic() + 15
    while time.monotonic() < deadline and any(_alive(p) for p in helpers):
        time.sleep(0.2)
    left = [p for p in helpers if _alive(p)]
    for p in left:
        os.kill(p, signal.SIGKILL)
    assert not left, f"still alive after the driver was killed: {left}"


def _a_worker_killed_at_seed_1(spec):
    from abm.sweep import simulate

    if spec.seed == 1:
        os.kill(os.getpid(), signal.SIGKILL)  # as the kernel's out-of-memory killer does
    return simulate(spec)


def test_a_killed_worker_ends_the_sweep_with_one_line(tmp_path, monkeypatch):
    from abm import sweep as sweep_mod

    monkeypatch.setattr(sweep_mod, "simulate", _a_worker_killed_at_seed_1)
    specs = build_experiment({"experiment": "w", "t_max": 300.0}, "w", seeds=3).run_specs()
    db = tmp_path / "w.duckdb"
    with pytest.raises(sweep_mod.ExecutorError, match="a worker process died"):
        sweep(specs, db, workers=2, progress=False)
    with Store(db, read_only=True) as store:
        assert store.query("SELECT status FROM sweep_progress").status.tolist() == ["interrupted"]
