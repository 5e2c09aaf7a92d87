"""abm serve: the runs of a database over local HTTP, read without blocking its writer."""

from __future__ import annotations

import datetime as dt
import json
import os
import signal
import socket
import subprocess
import sys
import textwrap
import time
import urllib.error
import urllib.request
from pathlib import Path

import duckdb
import pytest

from abm import cli
from abm.config import build_experiment
from abm.store import Store
from abm.sweep import sweep
from analysis import serve
from analysis.view import run_html


@pytest.fixture(scope="module")
def db(tmp_path_factory):
    path = tmp_path_factory.mktemp("serve") / "s.duckdb"
    sp = build_experiment({"experiment": "sp", "game": "spatial", "p_s": 0.002, "t_max": 600.0,
                           "record_trajectories": True}, "sp", seeds=1)
    bare = build_experiment({"experiment": "bare", "t_max": 300.0}, "bare", seeds=2)
    sweep(sp.run_specs() + bare.run_specs(), path, progress=False)
    # a copy as written before sweeps recorded their progress, to read both kinds
    (path.parent / "with_progress.duckdb").write_bytes(path.read_bytes())
    con = duckdb.connect(str(path))
    con.execute("INSERT INTO runs SELECT * REPLACE ('zz-failed' AS run_id, 'failed' AS status, "
                "'boom' AS error) FROM runs WHERE experiment = 'bare' LIMIT 1")
    con.execute("DROP TABLE sweep_progress")
    con.close()
    return path


def test_progress_comes_from_the_sweeps_own_record(db):
    con = duckdb.connect(str(db.parent / "with_progress.duckdb"), read_only=True)
    try:
        data = serve.progress(con)
    finally:
        con.close()
    assert data["counts"] == {"runs": 3, "ok": 3, "failed": 0, "experiments": 2}
    (row,) = data["sweeps"]
    assert (row["total"], row["done"], row["failed"], row["left"]) == (3, 3, 0, 0)
    assert row["finished"] and row["status"] == "done" and row["rate_per_s"] > 0


@pytest.fixture
def server(db):
    srv, thread = serve.start(db, port=0)
    yield srv
    srv.shutdown()
    srv.server_close()
    thread.join(5)


def get(url: str) -> tuple[int, str, bytes]:
    try:
        with urllib.request.urlopen(url, timeout=30) as r:
            return r.status, r.headers["Content-Type"], r.read()
    except urllib.error.HTTPError as exc:
        return exc.code, exc.headers["Content-Type"], exc.read()


def get_json(url: str) -> tuple[int, dict]:
    status, _, body = get(url)
    return status, json.loads(body)


def run_ids(db, where="TRUE"):
    with Store(db, read_only=True) as store:
        return store.query(f"SELECT run_id, experiment FROM runs WHERE {where} ORDER BY run_id")


def test_listing_and_the_json_api(server, db):
    status, ctype, body = get(server.url)
    assert status == 200 and ctype.startswith("text/html")
    text = body.decode()
    assert str(db) in text and "http:" not in text and "https:" not in text
    status, data = get_json(server.url + "api/runs")
    assert status == 200 and data["total"] == 4 and len(data["runs"]) == 4
    assert data["experiments"] == ["bare", "sp"]
    col = {c: i for i, c in enumerate(data["columns"])}
    assert {"run_id", "status", "class", "converged", "n_a_end", "record_trajectories"} <= set(col)
    status, data = get_json(server.url + "api/runs?experiment=sp")
    assert [r[col["experiment"]] for r in data["runs"]] == ["sp"]
    sp_class = data["runs"][0][col["class"]] or "none"
    status, data = get_json(server.url + "api/runs?class=none")
    assert data["total"] == (3 if sp_class != "none" else 4)  # foraging runs have no class
    status, data = get_json(server.url + f"api/runs?experiment=bare&class={sp_class}")
    assert data["total"] == (0 if sp_class != "none" else 3)
    status, data = get_json(server.url + "api/progress")
    assert status == 200 and data["sweeps"] is None
    assert data["counts"] == {"runs": 4, "ok": 3, "failed": 1, "experiments": 2}
    status, data = get_json(server.url + "api/summary")
    assert status == 200 and data["columns"][:2] == ["experiment", "game"]
    assert sorted(r[0] for r in data["rows"]) == ["bare", "sp"]
    assert get(server.url + "nope")[0] == 404


def test_a_runs_view_is_the_page_abm_view_writes(server, db):
    sp = run_ids(db, "experiment = 'sp'").run_id[0]
    status, ctype, body = get(server.url + f"run/{sp}")
    assert status == 200 and ctype.startswith("text/html")
    with Store(db, read_only=True) as store:
        assert body.decode() == run_html(store.con, sp)
    bare = run_ids(db, "experiment = 'bare'").run_id[0]
    status, _, body = get(server.url + f"run/{bare}")
    assert status == 404 and b"record_trajectories: true" in body
    assert get(server.url + "run/nope")[0] == 404


def test_no_connection_is_held_between_requests(server, db):
    for path in ("", "api/runs", "api/progress", "api/summary"):
        assert get(server.url + path)[0] == 200
    # a writer gets the file at once while the server runs
    con = duckdb.connect(str(db))
    con.execute("SELECT count(*) FROM runs").fetchone()
    con.close()


def test_progress_from_the_sweep_progress_table(tmp_path):
    path = tmp_path / "p.duckdb"
    con = duckdb.connect(str(path))
    con.execute("CREATE TABLE sweep_progress (sweep_id VARCHAR, total INTEGER, done INTEGER, "
                "failed INTEGER, started_at TIMESTAMP, updated_at TIMESTAMP)")
    start = dt.datetime(2025, 1, 1, 12, 0, 0)
    con.execute("INSERT INTO sweep_progress VALUES ('paper', 100, 30, 2, ?, ?), "
                "('old', 10, 9, 1, ?, ?)",
                [start, start + dt.timedelta(seconds=60), start - dt.timedelta(hours=1),
                 start - dt.timedelta(minutes=50)])
    con.close()
    now = (start + dt.timedelta(seconds=70)).replace(tzinfo=dt.UTC).timestamp()
    with serve.read_only(path) as con:
        p = serve.progress(con, now=now)
    assert p["counts"]["runs"] == 0  # no runs table yet
    paper, old = p["sweeps"]
    assert paper["sweep_id"] == "paper" and paper["rate_per_s"] == pytest.approx(0.5)
    assert paper["left"] == 68 and paper["time_left_s"] == pytest.approx(136)
    assert paper["updated_ago_s"] == pytest.approx(10) and not paper["finished"]
    assert old["finished"] and old["time_left_s"] == 0


HOLDER = textwrap.dedent("""
    import sys, time, duckdb
    con = duckdb.connect(sys.argv[1])
    print("held", flush=True)
    time.sleep(float(sys.argv[2]))
    con.close()
""")


def test_a_locked_database_is_retried_then_answers_503(server, db, monkeypatch):
    holder = subprocess.Popen([sys.executable, "-c", HOLDER, str(db), "1.5"],
                              stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "held"
        monkeypatch.setattr(serve, "LOCK_RETRY_S", 0.2)
        status, data = get_json(server.url + "api/progress")
        assert status == 503 and data["busy"]
        # with a retry window longer than the lock, the request waits for the writer
        monkeypatch.setattr(serve, "LOCK_RETRY_S", 5.0)
        started = time.monotonic()
        status, data = get_json(server.url + "api/progress")
        assert status == 200 and data["counts"]["runs"] == 4
        assert time.monotonic() - started < 5.0
    finally:
        holder.wait(10)


WRITER = textwrap.dedent("""
    import sys, time, duckdb
    path, n = sys.argv[1], int(sys.argv[2])
    waited = 0.0
    def connect():
        global waited
        while True:
            try:
                return duckdb.connect(path)
            except duckdb.IOException as exc:
                if "lock" not in str(exc).lower():
                    raise
                time.sleep(0.005)
                waited += 0.005
    con = connect()
    con.execute("CREATE TABLE IF NOT EXISTS sweep_progress (sweep_id VARCHAR, total INTEGER, "
                "done INTEGER, failed INTEGER, started_at DOUBLE, updated_at DOUBLE)")
    con.execute("INSERT INTO sweep_progress VALUES ('w', ?, 0, 0, ?, ?)", [n, time.time(),
                time.time()])
    con.close()
    for k in range(1, n + 1):
        con = connect()  # the writer holds the file only while committing
        con.begin()
        con.execute("INSERT INTO runs SELECT * REPLACE (? AS run_id) FROM runs "
                    "WHERE experiment = 'bare' AND status = 'ok' LIMIT 1", [f"w{k:03d}"])
        con.execute("UPDATE sweep_progress SET done = ?, updated_at = ?", [k, time.time()])
        con.commit()
        con.close()
        time.sleep(0.03)
    print(f"waited {waited:.3f}", flush=True)
""")


def test_following_a_sweep_that_writes_concurrently(db, tmp_path):
    copy = tmp_path / "live.duckdb"
    copy.write_bytes(Path(db).read_bytes())
    srv, thread = serve.start(copy, port=0)
    n = 25
    try:
        writer = subprocess.Popen([sys.executable, "-c", WRITER, str(copy), str(n)],
                                  stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        seen, statuses = [], []
        deadline = time.monotonic() + 60
        while writer.poll() is None and time.monotonic() < deadline:
            for path in ("api/progress", "api/runs"):
                status, data = get_json(srv.url + path)
                statuses.append(status)
                if path == "api/progress" and status == 200 and data["sweeps"]:
                    seen.append(data["sweeps"][0]["done"])
        out, err = writer.communicate(timeout=30)
        assert writer.returncode == 0, err
        waited = float(out.split()[-1])
        assert waited < 5.0  # the readers never kept the writer out for long
        assert statuses and all(s == 200 for s in statuses), statuses
        assert len(seen) >= 5 and seen == sorted(seen)  # the page follows the sweep
        status, data = get_json(srv.url + "api/progress")
        assert data["sweeps"][0]["done"] == n and data["sweeps"][0]["finished"]
        assert data["counts"]["runs"] == 4 + n
        assert data["sweeps"][0]["rate_per_s"] > 0
    finally:
        srv.shutdown()
        srv.server_close()
        thread.join(5)


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_abm_serve_command_line(db, tmp_path, capsys):
    assert cli.main(["serve", str(tmp_path / "none.duckdb")]) == 2
    assert "no such database" in capsys.readouterr().err
    with socket.socket() as busy:
        busy.bind(("127.0.0.1", 0))
        busy.listen()
        port = busy.getsockname()[1]
        assert cli.main(["serve", str(db), "--port", str(port)]) == 2
        err = capsys.readouterr().err
        assert "cannot listen on 127.0.0.1" in err and err.count("\n") == 1
    # another loopback address than 127.0.0.1: served, with a warning
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    proc = subprocess.Popen([sys.executable, "-m", "abm.cli", "serve", str(db), "--port", "0",
                             "--host", "127.0.0.2"], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, env=env)
    try:
        line = proc.stdout.readline()
        assert line.startswith(f"serving {db} at http://127.0.0.2:"), line
        url = line.split(" at ")[1].split()[0]
        status, data = get_json(url + "api/progress")
        assert status == 200 and data["counts"]["runs"] == 4
    finally:
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=10)
    assert proc.returncode == 0
    assert "warning: --host 127.0.0.2" in err


def test_listing_opens_a_run_in_the_browser(server, db):
    from analysis.view.browser import BrowserMissingError, chromium, requests_made, wait_ready

    sp = run_ids(db, "experiment = 'sp'").run_id[0]
    try:
        with chromium(performance_log=True) as driver:
            from selenium.webdriver.common.by import By
            from selenium.webdriver.support.ui import Select

            requests_made(driver)  # drop the browser's start-up entries
            driver.get(server.url)
            deadline = time.monotonic() + 20
            while time.monotonic() < deadline and not driver.find_elements(
                    By.CSS_SELECTOR, "#runs a"):
                time.sleep(0.05)
            assert "4 runs" in driver.find_element(By.ID, "shown").text
            assert "4 runs in the database (3 ok, 1 failed)" in driver.find_element(
                By.ID, "progress").text
            Select(driver.find_element(By.ID, "experiment")).select_by_value("bare")
            deadline = time.monotonic() + 10
            while time.monotonic() < deadline and driver.find_element(
                    By.ID, "shown").text != "3 runs":
                time.sleep(0.05)
            assert driver.find_element(By.ID, "shown").text == "3 runs"
            assert not driver.find_elements(By.CSS_SELECTOR, "#runs a")  # no trajectories
            Select(driver.find_element(By.ID, "experiment")).select_by_value("sp")
            deadline = time.monotonic() + 10
            while time.monotonic() < deadline and not driver.find_elements(
                    By.CSS_SELECTOR, "#runs a"):
                time.sleep(0.05)
            driver.find_element(By.CSS_SELECTOR, "#runs a").click()
            wait_ready(driver)
            assert driver.execute_script("return window.abmView.meta.run_id;") == sp
            urls = requests_made(driver)
            assert urls and all(u.startswith(server.url) for u in urls), urls
            assert f"{server.url}run/{sp}" in urls
    except BrowserMissingError as exc:
        pytest.skip(f"headless Chromium unavailable: {exc}")


def test_the_listing_page_follows_a_sweep(db, tmp_path):
    from analysis.view.browser import BrowserMissingError, chromium

    copy = tmp_path / "followed.duckdb"
    copy.write_bytes(Path(db).read_bytes())
    srv, thread = serve.start(copy, port=0)
    try:
        with chromium() as driver:
            from selenium.webdriver.common.by import By

            def text(element_id):
                return driver.find_element(By.ID, element_id).text

            def wait_for(check, seconds=20.0):
                deadline = time.monotonic() + seconds
                while time.monotonic() < deadline and not check():
                    time.sleep(0.1)
                return check()

            driver.get(srv.url)
            assert wait_for(lambda: text("shown") == "4 runs")
            assert "no sweep_progress table" in text("progress")
            writer = subprocess.Popen([sys.executable, "-c", WRITER, str(copy), "10"],
                                      stdout=subprocess.PIPE, stderr=subprocess.PIPE)
            # the page refreshes by itself while the sweep writes, and catches up at the end
            assert wait_for(lambda: "runs done" in text("progress"))
            assert writer.wait(60) == 0
            assert wait_for(lambda: "10 / 10 runs done" in text("progress")), text("progress")
            assert "finished" in text("progress") and "runs/min" in text("progress")
            assert wait_for(lambda: text("shown") == "14 runs"), text("shown")
            rows = driver.find_elements(By.CSS_SELECTOR, "#summary tbody tr")
            bare = [r.text for r in rows if r.text.startswith("bare")]
            assert bare and " 12 " in f" {bare[0]} ", bare  # 2 + 10 runs of 'bare', 1 failed
    except BrowserMissingError as exc:
        pytest.skip(f"headless Chromium unavailable: {exc}")
    finally:
        srv.shutdown()
        srv.server_close()
        thread.join(5)
