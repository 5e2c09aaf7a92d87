"""abm view: the page's data, the command line, and the page itself in headless Chromium.

The browser tests compare what the page drew with what Python computes from the same
database: robot positions (analysis.trajectories) through the page's world-to-pixel
transform, the colour of the canvas under each isolated robot, word labels
(analysis.render.word_labels), the counters against the snapshots, the contacts of the
moment. They skip, saying why, where Chromium or its driver is missing.
"""

from __future__ import annotations

import json
import math
import time

import numpy as np
import pandas as pd
import pytest

from abm import cli
from abm.config import build_experiment
from abm.store import Store
from abm.sweep import sweep
from analysis.render import word_labels
from analysis.trajectories import poses_at
from analysis.view import page_html, run_chunk
from analysis.view.data import HEADING_SCALE
from analysis.view.encode import ChunkWriter, decode_column, smallest_int_type

STATE_RGB = {"U": (0x8C, 0x8C, 0x8C), "A": (0x1B, 0x9E, 0x77), "B": (0xD9, 0x5F, 0x02)}


@pytest.fixture(scope="module")
def db(tmp_path_factory):
    path = tmp_path_factory.mktemp("view") / "v.duckdb"
    spatial = build_experiment({"experiment": "sp", "game": "spatial", "p_s": 0.002,
                                "p_sigma": 0.1, "t_max": 2000.0, "stop_at_convergence": False,
                                "record_trajectories": True, "record_contacts": True},
                               "sp", seeds=1)
    category = build_experiment({"experiment": "cat", "game": "category", "r0": 0.4,
                                 "p_s": 0.002, "p_sigma": 0.0, "t_max": 2000.0,
                                 "record_trajectories": True}, "cat", seeds=1)
    forage = build_experiment({"experiment": "fo", "t_max": 1500.0, "record_trajectories": True},
                              "fo", seeds=1)
    bare = build_experiment({"experiment": "bare", "t_max": 300.0}, "bare", seeds=1)
    sweep(spatial.run_specs() + category.run_specs() + forage.run_specs() + bare.run_specs(),
          path, progress=False)
    return path


@pytest.fixture(scope="module")
def runs(db):
    with Store(db, read_only=True) as store:
        table = store.query("SELECT * FROM runs")
        out = {}
        for run in table.itertuples():
            out[run.experiment] = {
                "run": run,
                "seg": store.query("SELECT * FROM segments WHERE run_id = ?", [run.run_id]),
                "snap": store.query("SELECT * FROM snapshots WHERE run_id = ? ORDER BY t",
                                    [run.run_id]),
                "games": store.query("SELECT * FROM games WHERE run_id = ?", [run.run_id]),
                "com": store.query("SELECT * FROM commitment_events WHERE run_id = ?",
                                   [run.run_id]),
                "contacts": store.query("SELECT * FROM contacts WHERE run_id = ?",
                                        [run.run_id]),
            }
    return out


# ------------------------------------------------------------------ data, no browser
def test_columns_round_trip_quantised_and_delta_coded():
    w = ChunkWriter()
    t = np.array([0.0, 0.0004, 1.2346, 7000.5, 7000.5])
    w.table("x", 5)
    w.column("x", "t", t, scale=1e-3, delta=True)
    w.column("x", "k", [3, 1, 2, -1, 200])
    w.column("x", "m", [1.0, float("nan"), 2.0, 3.0, float("nan")], null=-1)
    chunk = json.loads(json.dumps(w.finish()))
    assert np.allclose(decode_column(chunk, "x", "t"), [0.0, 0.0, 1.235, 7000.5, 7000.5])
    assert decode_column(chunk, "x", "k").tolist() == [3, 1, 2, -1, 200]
    m = decode_column(chunk, "x", "m")
    assert m[0] == 1 and np.isnan(m[1]) and np.isnan(m[4])
    # the narrowest type: 3..200 with a -1 needs int16, 0..255 fits uint8
    assert chunk["tables"]["x"]["columns"]["k"]["dtype"] == "int16"
    assert smallest_int_type(np.array([0, 255])) == np.uint8


def test_chunk_holds_every_segment_to_a_millimetre(db, runs):
    run = runs["sp"]["run"]
    with Store(db, read_only=True) as store:
        chunk = run_chunk(store.con, run.run_id)
    seg = runs["sp"]["seg"].sort_values(["robot", "t0"])
    assert chunk["tables"]["seg"]["n"] == len(seg)
    assert "t1" not in chunk["tables"]["seg"]["columns"]  # contiguous: t1 is the next t0
    assert np.abs(decode_column(chunk, "seg", "t0") - seg.t0.to_numpy()).max() <= 5e-4
    assert np.abs(decode_column(chunk, "seg", "x0") - seg.x0.to_numpy()).max() <= 5e-4
    h0 = decode_column(chunk, "seg", "h0")
    assert np.abs(np.angle(np.exp(1j * (h0 - seg.heading0.to_numpy())))).max() <= HEADING_SCALE
    ks = decode_column(chunk, "seg", "ks").astype(int)
    assert ((ks & 1) == (seg.kind == "rotate").to_numpy()).all()
    assert [("U", "A", "B")[k >> 1] for k in ks] == seg.state.tolist()
    # words and games merged in the game's order: a creation comes before that instant's games
    ops = decode_column(chunk, "ev", "op")
    assert (ops == 0).sum() == run.n_words_created
    assert len(ops) == run.n_words_created + len(runs["sp"]["games"])


def test_abm_view_writes_one_self_contained_page(db, runs, tmp_path, capsys):
    out = tmp_path / "run.html"
    run_id = runs["sp"]["run"].run_id
    assert cli.main(["view", str(db), "--run", run_id, "--out", str(out)]) == 0
    assert capsys.readouterr().out.strip() == str(out)
    text = out.read_text()
    assert run_id in text
    for external in ("http:", "https:", "<link", "src=", "@import", "url(", "//cdn"):
        assert external not in text, external
    # the default run is the first one with trajectories
    default = tmp_path / "default.html"
    assert cli.main(["view", str(db), "--out", str(default)]) == 0
    first = min(runs[name]["run"].run_id for name in ("sp", "cat", "fo"))
    assert f'"run_id":"{first}"' in default.read_text()


def test_abm_view_bad_input_is_one_line_and_exit_2(db, runs, tmp_path, capsys):
    bare = runs["bare"]["run"].run_id
    cases = [
        (["view", str(tmp_path / "none.duckdb")], "no such database"),
        (["view", str(db), "--run", "nope", "--out", str(tmp_path / "a.html")], "no run 'nope'"),
        (["view", str(db), "--run", bare, "--out", str(tmp_path / "a.html")],
         "record_trajectories: true"),
        (["view", str(db), "--out", str(tmp_path / "a.png")], "expected an .html file"),
    ]
    notdb = tmp_path / "text.duckdb"
    notdb.write_text("not a database")
    cases.append((["view", str(notdb), "--out", str(tmp_path / "a.html")], "cannot open"))
    empty = tmp_path / "empty.duckdb"
    sweep(build_experiment({"experiment": "e", "t_max": 250.0}, "e", seeds=1).run_specs(),
          empty, progress=False)
    cases.append((["view", str(empty), "--out", str(tmp_path / "a.html")],
                  "record_trajectories: true"))
    for argv, message in cases:
        assert cli.main(argv) == 2, argv
        err = capsys.readouterr().err
        assert message in err and err.count("\n") == 1, (argv, err)
    assert not (tmp_path / "a.html").exists()


def test_a_12000_s_run_of_50_robots_stays_under_5_mb(tmp_path):
    path = tmp_path / "long.duckdb"
    exp = build_experiment({"experiment": "long", "game": "spatial", "p_s": 0.002,
                            "stop_at_convergence": False, "record_trajectories": True},
                           "long", seeds=1)
    sweep(exp.run_specs(), path, progress=False)
    out = tmp_path / "long.html"
    assert cli.main(["view", str(path), "--out", str(out)]) == 0
    with Store(path, read_only=True) as store:
        n_seg = store.query("SELECT count(*) AS n FROM segments").n[0]
    assert n_seg > 100_000  # a real 12000 s run, not a short one
    assert out.stat().st_size < 5_000_000


# ------------------------------------------------------------------ in the browser
@pytest.fixture(scope="module")
def browser():
    from analysis.view.browser import BrowserMissingError, chromium

    try:
        with chromium(performance_log=True) as driver:
            yield driver
    except BrowserMissingError as exc:
        pytest.skip(f"headless Chromium unavailable: {exc}")


@pytest.fixture(scope="module")
def pages(db, runs, tmp_path_factory):
    folder = tmp_path_factory.mktemp("pages")
    out = {}
    with Store(db, read_only=True) as store:
        for name in ("sp", "cat", "fo"):
            path = folder / f"{name}.html"
            path.write_text(page_html(run_chunk(store.con, runs[name]["run"].run_id)))
            out[name] = path
        raw = folder / "raw.html"
        raw.write_text(page_html(run_chunk(store.con, runs["sp"]["run"].run_id,
                                           compress=False)))
        out["raw"] = raw
    return out


def open_page(driver, path):
    from analysis.view.browser import wait_ready

    driver.get(path.as_uri())
    wait_ready(driver)
    driver.execute_script("window.abmView.pause();")


def expected_pixels(seg: pd.DataFrame, t: float, tr: dict) -> pd.DataFrame:
    poses = poses_at(seg, t).sort_values("robot")
    poses["px"] = tr["width"] / 2 + (poses.x - tr["cx"]) * tr["scale"]
    poses["py"] = tr["height"] / 2 - (poses.y - tr["cy"]) * tr["scale"]
    return poses.reset_index(drop=True)


def canvas_pixel(driver, px: float, py: float) -> tuple[int, int, int]:
    return tuple(driver.execute_script(
        "var c = document.getElementById('arena'), d = window.abmView.transform.dpr;"
        "var p = c.getContext('2d').getImageData(Math.floor(arguments[0] * d),"
        " Math.floor(arguments[1] * d), 1, 1).data; return [p[0], p[1], p[2]];", px, py))


def check_frame(driver, seg, t, tolerance_px=1.0):
    """The last drawn frame shows time t (a button's change is drawn at the next animation
    frame: wait for it) with every robot where the segments put it."""
    deadline = time.monotonic() + 3
    frame = driver.execute_script("return window.abmView.lastFrame;")
    while abs(frame["t"] - t) > 1e-9 and time.monotonic() < deadline:
        time.sleep(0.01)
        frame = driver.execute_script("return window.abmView.lastFrame;")
    tr = driver.execute_script("return window.abmView.transform;")
    assert frame["t"] == pytest.approx(t, abs=1e-9)
    expected = expected_pixels(seg, t, tr)
    drawn = pd.DataFrame(frame["robots"])
    assert len(drawn) == len(expected)
    assert np.abs(drawn.px - expected.px).max() <= tolerance_px
    assert np.abs(drawn.py - expected.py).max() <= tolerance_px
    assert np.hypot(drawn.x - expected.x, drawn.y - expected.y).max() <= 0.003  # metres
    assert drawn.state.tolist() == expected.state.tolist()
    return drawn, tr


def test_drawn_positions_equal_the_segments_positions(browser, pages, runs):
    open_page(browser, pages["sp"])
    run, seg = runs["sp"]["run"], runs["sp"]["seg"]
    tr = browser.execute_script("return window.abmView.transform;")
    # the arena to scale: nest, A and B with 0.9 m around, centred
    span = run.source_distance + run.area_radius + 0.9
    assert tr["scale"] == pytest.approx(tr["width"] / (2 * span))
    assert (tr["cx"], tr["cy"]) == (0, 0)
    checked = 0
    for t in (0.0, 200.0, 431.25, 777.777, 1234.5678, 1999.9):
        browser.execute_script("window.abmView.setTime(arguments[0]);", t)
        drawn, _ = check_frame(browser, seg, t)
        # the canvas really holds each isolated robot's colour where it was drawn
        xy = drawn[["px", "py"]].to_numpy()
        dist = np.hypot(*(xy[:, None, :] - xy[None, :, :]).transpose(2, 0, 1))
        np.fill_diagonal(dist, np.inf)
        inside = ((xy[:, 0] > 10) & (xy[:, 0] < tr["width"] - 10) & (xy[:, 1] > 10)
                  & (xy[:, 1] < tr["height"] - 10))
        for r in np.flatnonzero(inside & (dist.min(axis=1) > 35)):
            rgb = canvas_pixel(browser, drawn.px[r], drawn.py[r])
            assert max(abs(a - b) for a, b in zip(rgb, STATE_RGB[drawn.state[r]],
                                                  strict=True)) <= 12, (t, r, rgb)
            checked += 1
    assert checked >= 5
    # and empty arena where no robot is: the far corner is white
    assert canvas_pixel(browser, 2, tr["height"] - 2) == (255, 255, 255)


def test_nest_and_sources_are_drawn_where_the_transform_puts_them(browser, pages, runs):
    open_page(browser, pages["sp"])
    run = runs["sp"]["run"]
    browser.execute_script("window.abmView.setTime(0);")  # robots start around the nest
    tr = browser.execute_script("return window.abmView.transform;")
    radius = run.area_radius * tr["scale"]
    for x, colour in ((-run.source_distance, STATE_RGB["A"]), (run.source_distance,
                                                               STATE_RGB["B"])):
        px, py = browser.execute_script("return window.abmView.toPixel(arguments[0], 0);", x)
        assert px == pytest.approx(tr["width"] / 2 + x * tr["scale"])
        assert py == pytest.approx(tr["height"] / 2)
        # a light tint of the source's colour (alpha 0.16 over white) up to its edge
        tint = tuple(round(255 + 0.16 * (c - 255)) for c in colour)
        for dx, dy in ((0, 0), (radius - 3, 0), (-radius + 3, 0), (0, radius - 3),
                       (0, -radius + 3)):
            rgb = canvas_pixel(browser, px + dx, py + dy)
            assert max(abs(a - b) for a, b in zip(rgb, tint, strict=True)) <= 6, (x, dx, dy)
        for dx, dy in ((radius + 3, 0), (-radius - 3, 0), (0, -radius - 3)):
            assert canvas_pixel(browser, px + dx, py + dy) == (255, 255, 255), (x, dx, dy)


def test_uncompressed_chunks_decode_the_same(browser, pages, runs):
    open_page(browser, pages["raw"])
    browser.execute_script("window.abmView.setTime(1500.25);")
    check_frame(browser, runs["sp"]["seg"], 1500.25)


def test_play_pause_step_and_the_slider(browser, pages, runs):
    from selenium.webdriver.common.action_chains import ActionChains
    from selenium.webdriver.common.by import By

    open_page(browser, pages["sp"])
    view = "return window.abmView"
    browser.execute_script("window.abmView.setTime(300); window.abmView.setSpeed(100);")
    browser.find_element(By.ID, "play").click()
    time.sleep(0.6)
    assert browser.execute_script(view + ".playing;")
    browser.find_element(By.ID, "play").click()  # pause
    paused_at = browser.execute_script(view + ".time;")
    assert 300 + 100 * 0.3 < paused_at < 300 + 100 * 3  # ran at about 100 s per second
    time.sleep(0.3)
    assert browser.execute_script(view + ".time;") == paused_at
    assert not browser.execute_script(view + ".playing;")
    # the drawn frame follows the time it shows
    check_frame(browser, runs["sp"]["seg"], paused_at)
    browser.find_element(By.ID, "step").click()
    assert browser.execute_script(view + ".time;") == pytest.approx(paused_at + 1.0)
    check_frame(browser, runs["sp"]["seg"], paused_at + 1.0)
    browser.find_element(By.ID, "back").click()
    assert browser.execute_script(view + ".time;") == pytest.approx(paused_at)
    # a click on the slider at 3/4 of its width sets the time to about 3/4 of the run
    slider = browser.find_element(By.ID, "slider")
    width = slider.size["width"]
    ActionChains(browser).move_to_element_with_offset(slider, int(width * 0.25), 0).click() \
        .perform()
    t = browser.execute_script(view + ".time;")
    t_end = runs["sp"]["run"].t_end
    assert abs(t / t_end - 0.75) < 0.03
    time.sleep(0.1)
    check_frame(browser, runs["sp"]["seg"], t)
    assert browser.find_element(By.ID, "clock").text == f"t = {t:.1f} s"


def quiet_snapshots(r, margin=0.01):
    """Snapshot times with no event within ``margin`` s (the order of simultaneous events
    and snapshots is the engine's business, not the page's)."""
    events = np.sort(np.concatenate([r["games"].t.to_numpy(), r["com"].t.to_numpy()]))
    snap = r["snap"]
    keep = []
    for row in snap.itertuples():
        i = np.searchsorted(events, row.t)
        near = [events[j] for j in (i - 1, i) if 0 <= j < len(events)]
        if all(abs(e - row.t) > margin for e in near):
            keep.append(row)
    return keep


@pytest.mark.parametrize("name", ["sp", "cat", "fo"])
def test_counters_equal_the_snapshots(browser, pages, runs, name):
    open_page(browser, pages[name])
    rows = quiet_snapshots(runs[name])
    assert len(rows) > 100
    words_seen = set()
    for row in rows[::-1][:: max(1, len(rows) // 40)]:  # backwards too: seeking replays
        browser.execute_script("window.abmView.setTime(arguments[0]);", row.t)
        counts = browser.execute_script("return window.abmView.counts;")
        assert (counts["n_a"], counts["n_b"], counts["n_u"]) == (row.n_a, row.n_b, row.n_u), row
        if name == "fo":  # no language game: no words, no word switches
            assert counts["n_words"] is None
            continue
        assert counts["n_words"] == row.n_words, row
        words_seen.add(row.n_words)
    if name == "fo":
        for box in ("show-labels", "show-games", "show-categories", "show-contacts"):
            assert not browser.find_element("id", box).is_displayed()
        browser.execute_script("window.abmView.setTime(arguments[0]);", rows[-1].t)
        check_frame(browser, runs[name]["seg"], rows[-1].t)
        return
    assert len(words_seen) > 1  # the vocabulary changed along the run
    if name == "cat":
        assert browser.find_element("id", "n-cats").text != "-"


def test_word_labels_equal_the_replayed_inventories(browser, pages, runs, db):
    open_page(browser, pages["sp"])
    run = runs["sp"]["run"]
    times = [250.0, 600.0, 1000.0, 1900.0]
    with Store(db, read_only=True) as store:
        expected = word_labels(store, run.run_id, int(run.n_robots), np.array(times))
    for k, t in enumerate(times):
        browser.execute_script("window.abmView.setTime(arguments[0]);", t)
        labels = [r["label"] for r in browser.execute_script(
            "return window.abmView.lastFrame;")["robots"]]
        assert labels == list(expected[:, k]), t


def test_contacts_and_games_of_the_moment(browser, pages, runs):
    open_page(browser, pages["sp"])
    browser.find_element("id", "show-contacts").click()
    contacts, games = runs["sp"]["contacts"], runs["sp"]["games"]
    assert len(contacts) and len(games)
    speed = browser.execute_script("return window.abmView.view.speed;")
    life = max(1.0, 0.5 * speed)
    for t in (500.3, 1100.7, 1800.05):
        browser.execute_script("window.abmView.setTime(arguments[0]);", t)
        counts = browser.execute_script("return window.abmView.counts;")
        active = ((contacts.t_start <= t) & (t < contacts.t_end)).sum()
        assert active > 0 and abs(counts["contacts"] - active) <= 1, t  # 1 ms rounding
        recent = ((games.t > t - life) & (games.t <= t)).sum()
        assert counts["games"] == min(recent, 400), t
    browser.find_element("id", "show-contacts").click()


def test_the_page_makes_no_network_request(browser, pages):
    from analysis.view.browser import requests_made

    requests_made(browser)  # drop earlier entries
    url = pages["sp"].as_uri()
    open_page(browser, pages["sp"])
    browser.find_element("id", "show-contacts").click()
    browser.find_element("id", "show-range").click()
    browser.execute_script("window.abmView.play();")
    time.sleep(0.5)
    browser.execute_script("window.abmView.pause();")
    assert requests_made(browser) == [url]
    assert browser.execute_script(
        "return performance.getEntriesByType('resource').length;") == 0


def test_the_page_reports_a_missing_decoder_instead_of_hanging(browser, pages):
    browser.get(pages["sp"].as_uri())
    # the same page in a browser without DecompressionStream (an old Safari)
    text = pages["sp"].read_text().replace(
        "<script>\n", "<script>window.DecompressionStream = undefined;\n", 1)
    old = pages["sp"].with_name("old.html")
    old.write_text(text)
    browser.get(old.as_uri())
    deadline = time.monotonic() + 10
    while time.monotonic() < deadline and not browser.execute_script(
            "return window.abmView && window.abmView.error;"):
        time.sleep(0.05)
    assert "DecompressionStream" in browser.execute_script("return window.abmView.error;")
    assert "cannot show this run" in browser.find_element("id", "message").text


def test_headings_turn_during_rotations(browser, pages, runs):
    open_page(browser, pages["sp"])
    seg = runs["sp"]["seg"]
    rot = seg[(seg.kind == "rotate") & (seg.t1 - seg.t0 > 0.5) & (seg.t0 > 300)].iloc[0]
    t = 0.5 * (rot.t0 + rot.t1)
    browser.execute_script("window.abmView.setTime(arguments[0]);", t)
    robot = browser.execute_script("return window.abmView.lastFrame;")["robots"][int(rot.robot)]
    expected = rot.heading0 + 0.5 * (rot.heading1 - rot.heading0)
    assert math.cos(robot["heading"] - expected) > math.cos(0.01)
    assert (robot["x"], robot["y"]) == pytest.approx((rot.x0, rot.y0), abs=1e-3)


def test_appended_chunks_continue_the_run(browser, db, runs, tmp_path):
    """The page's model takes a run piece by piece (the format of a later live mode)."""
    run = runs["sp"]["run"]
    with Store(db, read_only=True) as store:
        first = run_chunk(store.con, run.run_id, window=(0.0, 1000.0))
        rest = run_chunk(store.con, run.run_id, window=(1000.0, math.inf))
    first["meta"]["t_end"] = 1000.0
    del rest["meta"]
    page = tmp_path / "first.html"
    page.write_text(page_html(first))
    open_page(browser, page)
    assert 1000 <= float(browser.find_element("id", "slider").get_attribute("max")) < 1100
    browser.execute_script("window.abmView.setTime(900.5);")
    check_frame(browser, runs["sp"]["seg"], 900.5)
    browser.execute_async_script(
        "var done = arguments[arguments.length - 1];"
        "window.abmView.append(arguments[0]).then(function () { done(true); });", rest)
    assert float(browser.find_element("id", "slider").get_attribute("max")) == run.t_end
    for t in (1000.0, 1500.5, 1999.0):
        browser.execute_script("window.abmView.setTime(arguments[0]);", t)
        check_frame(browser, runs["sp"]["seg"], t)
    for row in [r for r in quiet_snapshots(runs["sp"]) if r.t > 1000][::10]:
        browser.execute_script("window.abmView.setTime(arguments[0]);", row.t)
        counts = browser.execute_script("return window.abmView.counts;")
        assert (counts["n_a"], counts["n_b"], counts["n_u"], counts["n_words"]) == (
            row.n_a, row.n_b, row.n_u, row.n_words), row
