"""A run watched while it is simulated: ``Simulation.tables_so_far``, ``abm run --live``.

The tables so far against the whole run's (the rows before the instant reached, the
segments cut there, nothing changed for the rest of the run); the live chunks against
the recorded run's chunk for the same config and seed (the same simulation: the same
segments, events, commitments, snapshots, failures); pausing stops the simulated time;
the command line; the live page in headless Chromium. No assertion on wall-clock
durations: waits have generous timeouts and end on the awaited state.
"""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
import time
import urllib.error
import urllib.request
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml

from abm.config import build_experiment
from abm.simulation import Simulation, run
from abm.store import Store
from abm.sweep import sweep
from analysis.view import run_chunk
from analysis.view.encode import decode_column
from tests.test_view_sources import SPEC

EVENT_TABLES = {"games": "t", "words": "t_created", "commitment_events": "t",
                "snapshots": "t", "word_events": "t", "first_words": "t", "messages": "t"}


@pytest.fixture(scope="module")
def spec():
    return build_experiment(dict(SPEC), "k3", seeds=1).run_specs()[0]


@pytest.fixture(scope="module")
def whole(spec):
    return {k: t.to_pandas() for k, t in run(spec.config, spec.seed, spec.experiment)
            .tables.items()}


def summary_of(spec, sim):
    return {"run_id": spec.run_id, "experiment": spec.experiment, "seed": spec.seed,
            "status": "running", "t_end": sim.env.now, "config": spec.config.to_dict()}


# ------------------------------------------------------------------ tables_so_far
def test_tables_so_far_are_the_runs_tables_up_to_the_instant_reached(spec, whole):
    sim = Simulation(spec.config, spec.seed)
    with pytest.raises(RuntimeError, match="not started"):
        sim.tables_so_far(spec.run_id, summary_of(spec, sim))
    sim.run(until=0.0)  # started, nothing simulated yet
    first = sim.tables_so_far(spec.run_id, summary_of(spec, sim))
    assert first["segments"].num_rows == 0 and first["snapshots"].num_rows == 0
    t = 650.0
    assert sim.run(until=t) == t
    part = {k: v.to_pandas() for k, v in sim.tables_so_far(spec.run_id,
                                                           summary_of(spec, sim)).items()}
    assert part["runs"].status[0] == "running"
    for name, column in EVENT_TABLES.items():
        p, w = part[name], whole[name]
        assert len(p) and p[column].max() <= t, name
        pd.testing.assert_frame_equal(p[p[column] < t].reset_index(drop=True),
                                      w[w[column] < t].reset_index(drop=True), obj=name)
    # segments: every one started before t, those going on cut at t
    ps, ws = part["segments"], whole["segments"]
    ws = ws[ws.t0 < t].reset_index(drop=True)
    assert len(ps) == len(ws) and ps.t1.max() == t
    same = ["robot", "t0", "x0", "y0", "heading0", "kind", "state", "area"]
    pd.testing.assert_frame_equal(ps[same], ws[same])
    assert np.array_equal(ps.t1, np.minimum(ws.t1, t))
    cut = ws.t1 > t
    assert cut.sum() >= 40  # (most robots are mid-segment)
    frac = (t - ws.t0[cut]) / (ws.t1[cut] - ws.t0[cut])
    assert np.allclose(ps.x1[cut], ws.x0[cut] + (ws.x1[cut] - ws.x0[cut]) * frac, atol=1e-9)
    assert np.array_equal(ps.t1[~cut], ws.t1[~cut]) and np.array_equal(ps.x1[~cut], ws.x1[~cut])
    # since: only rows that end before it are left out
    later = sim.tables_so_far(spec.run_id, summary_of(spec, sim), since=600.0)
    later = later["segments"].to_pandas()
    kept = ps[ps.t1 >= 600.0].reset_index(drop=True)
    assert len(later) < len(ps)
    pd.testing.assert_frame_equal(later[later.t1 >= 600.0].reset_index(drop=True), kept)
    # nothing changed: the run goes on to the same end
    sim.run()
    end = {k: v.to_pandas() for k, v in sim.tables(spec.run_id, summary_of(spec, sim)).items()}
    for name in (*EVENT_TABLES, "segments", "categories"):
        if name in whole:
            pd.testing.assert_frame_equal(end[name], whole[name], obj=name)
    after = sim.tables_so_far(spec.run_id, summary_of(spec, sim))  # at the end: the tables
    pd.testing.assert_frame_equal(after["segments"].to_pandas(), whole["segments"])


# ------------------------------------------------------------------ the live server
def get_json(url: str, timeout: float = 60) -> tuple[int, dict]:
    try:
        with urllib.request.urlopen(url, timeout=timeout) as r:
            return r.status, json.loads(r.read())
    except urllib.error.HTTPError as exc:
        return exc.code, json.loads(exc.read())


def post_json(url: str, body, content_type: str = "application/json",
              headers: dict | None = None) -> tuple[int, dict]:
    data = body if isinstance(body, bytes) else json.dumps(body).encode()
    request = urllib.request.Request(url, data=data, method="POST",
                                     headers={"Content-Type": content_type, **(headers or {})})
    try:
        with urllib.request.urlopen(request, timeout=60) as r:
            return r.status, json.loads(r.read())
    except urllib.error.HTTPError as exc:
        return exc.code, json.loads(exc.read())


def wait_for(predicate, timeout: float = 120.0, what: str = "the condition"):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        value = predicate()
        if value:
            return value
        time.sleep(0.05)
    raise AssertionError(f"timed out waiting for {what}")


@pytest.fixture
def served():
    """A LiveRun served on a free port; stopped after the test."""
    from analysis.serve import start_live

    made = []

    def serve(live):
        server, thread = start_live(live)
        made.append((live, server, thread))
        return server.url

    yield serve
    for live, server, thread in made:
        live.close()
        server.shutdown()
        server.server_close()
        thread.join(10)


def fetch_all(url: str, timeout: float = 180.0) -> list[dict]:
    """Every chunk of a live run, from its server, until the run has ended."""
    chunks: list[dict] = []
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        status, answer = get_json(f"{url}api/chunks?from={len(chunks)}&wait=5")
        assert status == 200
        chunks += answer["chunks"]
        assert [c["seq"] for c in chunks] == list(range(len(chunks)))
        if answer["status"]["done"] and len(chunks) == answer["status"]["chunks"]:
            return chunks
    raise AssertionError("the live run did not end in time")


def test_live_chunks_are_the_recorded_runs_chunk(spec, served, tmp_path):
    """Streamed in pieces, the run is the one a sweep records: the same segments, events,
    commitments, category events, snapshots, failures and final description."""
    from analysis.view.live import LiveRun

    db = tmp_path / "rec.duckdb"
    sweep([spec], db, progress=False)
    with Store(db, read_only=True) as store:
        full = run_chunk(store.con, spec.run_id, contacts=False)
    live = LiveRun(spec, speed=2000.0, max_step_s=80.0)
    url = served(live)
    status, page = 200, urllib.request.urlopen(url, timeout=60).read().decode()
    assert status == 200 and '"live":' in page and spec.run_id in page
    chunks = fetch_all(url)
    assert len(chunks) >= 10  # streamed, not sent at the end
    assert all("meta" not in c for c in chunks[:-1]) and chunks[-1]["meta"] == full["meta"]
    ends = [c["t_end"] for c in chunks]
    assert ends == sorted(ends) and ends[-1] == full["meta"]["t_end"] == 1200.0
    for table, spec_ in full["tables"].items():
        parts = [c for c in chunks if table in c["tables"]]
        assert sum(c["tables"][table]["n"] for c in parts) == spec_["n"], table
        assert set(spec_["columns"]) == set(parts[-1]["tables"][table]["columns"]), table
        if table == "seg":  # each chunk by robot: the run's order is robot, then time
            key = np.lexsort((np.concatenate([decode_column(c, "seg", "t0") for c in parts]),
                              np.concatenate([decode_column(c, "seg", "robot") for c in parts])))
        for column in spec_["columns"]:
            got = np.concatenate([decode_column(c, table, column) for c in parts])
            if table == "seg":
                got = got[key]
            assert np.array_equal(got, decode_column(full, table, column), equal_nan=True), (
                table, column)
    assert [w for c in chunks for w in c["words"]] == full["words"]
    assert sorted(f for c in chunks for f in c["failed"]) == full["failed"] != []
    assert chunks[-1]["ends"] == full["ends"]
    assert live.result is not None and live.error is None


def test_pausing_stops_the_simulated_time(served):
    from analysis.view.live import LiveRun

    spec = build_experiment({"experiment": "pause", "game": "spatial", "p_s": 0.002,
                             "t_max": 12000.0}, "pause", seeds=1).run_specs()[0]
    live = LiveRun(spec, speed=100.0)
    url = served(live)
    assert get_json(url + "api/status")[1]["started"] is False  # until the page is opened
    urllib.request.urlopen(url, timeout=60).read()
    wait_for(lambda: get_json(url + "api/status")[1]["t"] > 5.0, what="the run to advance")
    status, answer = post_json(url + "api/control", {"pause": True})
    assert status == 200 and answer["paused"] is True
    t_paused, chunks = answer["t"], answer["chunks"]
    assert live.sim.env.now == t_paused  # the page holds everything simulated
    time.sleep(1.5)  # 150 simulated seconds at this speed, were it running
    status, now = get_json(url + "api/status")
    assert (now["t"], now["chunks"], now["paused"]) == (t_paused, chunks, True)
    assert live.sim.env.now == t_paused
    status, answer = post_json(url + "api/control", {"pause": False, "speed": 400})
    assert status == 200 and answer["paused"] is False and answer["speed"] == 400
    wait_for(lambda: get_json(url + "api/status")[1]["t"] > t_paused + 20,
             what="the run to go on")
    # controls the page cannot have sent are refused, each with its reason
    for body, kind, headers, code in [
            ({"pause": "yes"}, "application/json", {}, 400),
            ({"speed": -3}, "application/json", {}, 400),
            ({"speed": True}, "application/json", {}, 400),
            ({"stop": True}, "application/json", {}, 400),
            (b"pause=true", "application/x-www-form-urlencoded", {}, 415),
            (b"{not json", "application/json", {}, 400),
            ({"pause": True}, "application/json", {"Origin": "http://evil.example"}, 403),
            ({"pause": True}, "application/json", {"Host": "evil.example"}, 403)]:
        status, answer = post_json(url + "api/control", body, kind, headers)
        assert status == code and answer["error"], (body, status, answer)
    assert get_json(url + "api/status")[1]["paused"] is False
    assert get_json(url + "api/chunks?from=x")[0] == 400
    rebound = urllib.request.Request(url + "api/status", headers={"Host": "evil.example:80"})
    with pytest.raises(urllib.error.HTTPError) as refused:  # a name made to point here
        urllib.request.urlopen(rebound, timeout=60)
    assert refused.value.code == 403


def test_abm_run_live_serves_the_run_and_writes_it_with_db(tmp_path):
    config = tmp_path / "live.yaml"
    config.write_text(yaml.safe_dump({**SPEC, "t_max": 640.0}))
    spec = build_experiment({**SPEC, "t_max": 640.0}, "k3", seeds=1).run_specs()[0]
    db = tmp_path / "live.duckdb"
    proc = subprocess.Popen(
        [sys.executable, "-m", "abm.cli", "run", str(config), "--seeds", "2", "--live",
         "--port", "0", "--speed", "5000", "--db", str(db)],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=Path.cwd(),
        env={**os.environ, "PYTHONWARNINGS": "ignore::RuntimeWarning"},  # (engine's nan * 0)
        # Ctrl-C reaches it even when the suite runs as a shell's background job (which
        # ignores SIGINT, and so would every child: Python keeps an ignored SIGINT ignored)
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    try:
        line = proc.stdout.readline()
        url = re.search(r"http://127\.0\.0\.1:\d+/", line).group(0)
        assert f"run {spec.run_id} (k3, seed 0)" in line
        with Store(db, read_only=True) as store:  # checked at the start, nothing written yet
            assert store.query("SELECT count(*) AS n FROM runs").n[0] == 0
        urllib.request.urlopen(url, timeout=60).read()
        wait_for(lambda: get_json(url + "api/status")[1]["done"], what="the run's end")
        line = proc.stdout.readline()  # the end: written
        assert "ended at t = 640 s; written to" in line, line
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 0, err
    assert err.splitlines() == [
        f"--live: 2 runs in {config}; watching the first (k3, seed 0; --seeds and --set "
        "choose another)", "stopped"]
    recorded = tmp_path / "rec.duckdb"
    sweep([spec], recorded, progress=False)
    with Store(db, read_only=True) as a, Store(recorded, read_only=True) as b:
        for name in ("segments", "games", "words", "commitment_events", "snapshots",
                     "messages", "first_words", "word_events"):
            pd.testing.assert_frame_equal(
                a.query(f"SELECT * FROM {name} ORDER BY ALL"),
                b.query(f"SELECT * FROM {name} ORDER BY ALL"), obj=name)
        runs = [s.query("SELECT * EXCLUDE (wall_s, started_at, n_events) FROM runs")
                for s in (a, b)]
        pd.testing.assert_frame_equal(*runs)


def test_abm_run_live_bad_input_is_one_line_and_exit_2(tmp_path, capsys):
    from abm import cli

    config = tmp_path / "c.yaml"
    config.write_text("experiment: c\nt_max: 300\n")
    cases = [
        (["--live", "--speed", "0"], "--speed: expected a finite number > 0"),
        (["--live", "--speed", "nan"], "--speed: expected a finite number > 0"),
        (["--live", "--speed", "1e9"], "--speed: expected simulated seconds per second"),
        (["--live", "--port", "70000"], "--port: expected 0 to 65535"),
        (["--live", "--dask", "local"], "--dask: not with --live"),
        (["--live", "--workers", "2"], "--workers: not with --live"),
        (["--live", "--dry-run"], "--dry-run: not with --live"),
        (["--speed", "5"], "--speed: only with --live"),
        (["--port", "5"], "--port: only with --live"),
        (["--live", "--db", str(tmp_path)], "folder"),
    ]
    for extra, message in cases:
        assert cli.main(["run", str(config), *extra]) == 2, extra
        err = capsys.readouterr().err
        assert message in err and err.count("\n") == 1, (extra, err)


# ------------------------------------------------------------------ the page, in Chromium
@pytest.fixture(scope="module")
def browser():
    from analysis.view.browser import BrowserMissingError, chromium

    try:
        with chromium() as driver:
            yield driver
    except BrowserMissingError as exc:
        pytest.skip(f"headless Chromium unavailable: {exc}")


def test_the_live_page_shows_the_run_as_it_is_simulated(browser, served):
    from selenium.webdriver.common.by import By

    from analysis.view.browser import wait_ready
    from analysis.view.live import LiveRun
    from tests.test_view import check_frame

    spec = build_experiment({"experiment": "watch", "game": "spatial", "p_s": 0.002,
                             "t_max": 900.0, "stop_at_convergence": False}, "watch",
                            seeds=1).run_specs()[0]
    live = LiveRun(spec, speed=100.0)
    url = served(live)
    browser.get(url)
    wait_ready(browser, timeout=60)

    def page(what):
        return browser.execute_script("return window.abmView." + what + ";")

    assert page("live")["status"]["speed"] == 100
    assert browser.find_element(By.ID, "speed").get_attribute("value") == "100"
    t1 = wait_for(lambda: page("time") > 30 and page("time"), what="the page's time")
    first = pd.DataFrame(page("lastFrame")["robots"])
    wait_for(lambda: page("time") > t1 + 40, what="the page's time to go on")
    second = pd.DataFrame(page("lastFrame")["robots"])
    assert page("live")["received"] >= 3 and page("playing")
    moved = np.hypot(second.x - first.x, second.y - first.y) > 0.05
    assert moved.sum() >= 25, moved.sum()  # the swarm moves on the page
    # pausing the page pauses the simulation
    browser.find_element(By.ID, "play").click()
    wait_for(lambda: live.status()["paused"], what="the simulation to pause")
    wait_for(lambda: page("live")["status"]["paused"], what="the page to hear of it")
    t_sim, shown = live.status()["t"], page("time")
    time.sleep(1.0)
    assert live.status()["t"] == t_sim == live.sim.env.now and page("time") == shown
    assert "paused" in browser.find_element(By.ID, "live-status").text
    # what it draws is the simulation's (while paused, the thread is idle: read it)
    so_far = live.sim.tables_so_far(live.run_id, live._row())["segments"].to_pandas()
    wait_for(lambda: page("model.tEnd") == t_sim, what="the last chunk on the page")
    for t in (t1, t_sim - 3.3):
        browser.execute_script("window.abmView.setTime(arguments[0]);", t)
        check_frame(browser, so_far, t)
    # resumed, the run goes to its end, which the page then replays
    browser.find_element(By.ID, "play").click()
    assert live.wait(180)
    wait_for(lambda: page("live")["done"], what="the page to receive the end")
    assert page("model.tEnd") == 900.0 and "ended" in browser.find_element(
        By.ID, "live-status").text
    browser.execute_script("window.abmView.pause();")
    whole = live.result["segments"].to_pandas()
    for t in (t1, 600.5, 899.0):
        browser.execute_script("window.abmView.setTime(arguments[0]);", t)
        check_frame(browser, whole, t)
