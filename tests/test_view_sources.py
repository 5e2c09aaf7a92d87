"""The view and the renderer with any number of sources, sources that change, depletion and
failures (docs/model.md §16), on one run of three sources whose B is removed, a D added
and A moved, with stocks and robots that fail.

Without a browser: the sources' epochs against the simulation's own arena history, the
failed robots read from the segments against the simulation's failures, the chunk's
per-source columns against the snapshots. In headless Chromium: the drawn positions and
colours (robots committed to C in C's colour), the sources drawn where and when they are
(B gone after its removal, D only after it appears, A at its new place after its move),
the counters against the snapshots, failed robots hollow; the paper's two-source runs
keep their look (tests/test_view.py). The renderer: the same on its frames.
"""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest

from abm.config import build_experiment, make_config
from abm.motion import SOURCE_NAMES
from abm.simulation import Simulation
from abm.store import Store
from abm.sweep import sweep
from analysis.trajectories import failed_robots, source_epochs
from analysis.view import page_html, run_chunk
from analysis.view.__main__ import SOURCES_RUN
from analysis.view.data import CAUSES, STATE_CODES
from analysis.view.encode import decode_column
from tests.test_view import canvas_pixel, check_frame, open_page, quiet_snapshots

# three sources, B removed at 600 s, D added at 700 s, A moved at 800 s, stocks, failures
SPEC = SOURCES_RUN
PALETTE = ["#1b9e77", "#d95f02", "#7570b3", "#e7298a", "#66a61e", "#e6ab02", "#a6761d",
           "#1f78b4", "#e31a1c", "#6a3d9a", "#17becf", "#fb9a99"]
RGB = {"U": (0x8C, 0x8C, 0x8C), **{SOURCE_NAMES[k]: tuple(int(c[i:i + 2], 16)
                                                         for i in (1, 3, 5))
                                   for k, c in enumerate(PALETTE)}}


@pytest.fixture(scope="module")
def db(tmp_path_factory):
    path = tmp_path_factory.mktemp("k3") / "k3.duckdb"
    sweep(build_experiment(dict(SPEC), "k3", seeds=1).run_specs(), path, progress=False)
    return path


@pytest.fixture(scope="module")
def rec(db):
    with Store(db, read_only=True) as store:
        run = store.query("SELECT * FROM runs").iloc[0]
        q = {name: store.query(f"SELECT * FROM {name} WHERE run_id = ?", [run.run_id])
             for name in ("segments", "snapshots", "commitment_events", "games")}
        chunk = run_chunk(store.con, run.run_id)
    q["snapshots"] = q["snapshots"].sort_values("t").reset_index(drop=True)
    return {"run": run, "chunk": chunk, **q}


@pytest.fixture(scope="module")
def sim(rec):
    """The same run simulated here, to read the engine's own state at its end."""
    run = rec["run"]
    s = Simulation(make_config(json.loads(run.config_json)), int(run.seed))
    s.run()
    return s


# ------------------------------------------------------------------ data, no browser
def test_the_run_exercises_what_the_view_must_show(rec):
    com, seg = rec["commitment_events"], rec["segments"]
    assert {"C", "D"} <= set(seg.state)  # robots committed to the third and the added source
    assert {"failure", "depletion"} <= set(com.cause)
    assert rec["snapshots"].n_failed.max() > 0


def test_source_epochs_are_the_simulations_arena_history(rec, sim):
    epochs = source_epochs(rec["run"])
    history = sim.sources.history
    assert [e["t"] for e in epochs] == [t for t, _ in history] == [0.0, 600.0, 700.0, 800.0]
    for epoch, (_, arena) in zip(epochs, history, strict=True):
        got = np.array([s[:3] for s in epoch["sources"]])
        assert np.array_equal(got[:, :2], arena.centres[1:])
        assert np.array_equal(got[:, 2], arena.radii[1:])
        assert [s[3] for s in epoch["sources"]] == arena.present[1:].tolist()
    # the paper's two when the run has no sources column
    paper = pd.Series({"sources": None, "source_events": None, "source_distance": 1.5,
                       "area_radius": 0.2})
    assert source_epochs(paper) == [{"t": 0.0, "sources": [[-1.5, 0.0, 0.2, True],
                                                           [1.5, 0.0, 0.2, True]]}]


def test_the_scaled_arena_is_drawn_as_the_engine_used_it(tmp_path):
    """arena_scale: density (docs/model.md §1.1): the epochs, the renderer's frame and the
    page's geometry are the engine's scaled arena, not the config's unscaled keys."""
    from abm.motion import Arena
    from analysis.render import _arena_limits

    spec = {"experiment": "scaled", "n_robots": 200, "arena_scale": "density", "t_max": 250.0,
            "t_warmup": 200.0, "record_trajectories": True}
    path = tmp_path / "scaled.duckdb"
    sweep(build_experiment(spec, "scaled", seeds=1).run_specs(), path, progress=False)
    with Store(path, read_only=True) as store:
        run = store.query("SELECT * FROM runs").iloc[0]
        seg = store.query("SELECT robot, x0, y0 FROM segments ORDER BY robot, t0")
        meta = run_chunk(store.con, run.run_id)["meta"]
    arena = Arena.from_config(make_config(json.loads(run.config_json)))
    assert arena.radius > 1.5 * float(run.area_radius)  # scaled by sqrt(200 / 50) = 2
    got = np.array([s[:3] for s in source_epochs(run)[0]["sources"]])
    assert np.array_equal(got[:, :2], arena.centres[1:])
    assert np.array_equal(got[:, 2], arena.radii[1:])
    assert meta["area_radius"] == arena.radius
    assert meta["source_distance"] == -arena.centres[1][0]
    x0, x1, y0, y1 = _arena_limits(run, source_epochs(run))
    reach = -arena.centres[1][0] + arena.radius  # the far edge of a source
    assert x0 < -reach and reach < x1 and y0 < -arena.radius and arena.radius < y1
    # the robots start in the scaled start square, within the frame
    start = seg.groupby("robot").head(1)
    assert (start.x0.abs() < x1).all() and (start.y0.abs() < y1).all()


def test_failed_robots_read_from_the_segments_are_the_simulations(rec, sim):
    failed = failed_robots(rec["segments"])
    expected = {int(r): float(sim.failures.times[r]) for r in np.flatnonzero(sim.failures.failed)}
    assert len(expected) == 5
    assert failed == expected
    # committed ones among them have their failure event at that instant
    com = rec["commitment_events"]
    for row in com[com.cause == "failure"].itertuples():
        assert failed[row.robot] == row.t
    assert failed_robots(rec["segments"][~rec["segments"].robot.isin(list(failed))]) == {}
    assert rec["chunk"]["failed"] == [[r, t] for r, t in sorted(expected.items())]


def test_replayed_words_drop_failed_robots_as_the_game_does(rec, sim, db):
    from analysis.render import word_labels

    run = rec["run"]
    failed = failed_robots(rec["segments"])
    with Store(db, read_only=True) as store:
        labels = word_labels(store, run.run_id, int(run.n_robots), np.array([run.t_end]),
                             failed)
        kept = word_labels(store, run.run_id, int(run.n_robots), np.array([run.t_end]))
    expected = ["" if not inv else (str(min(inv)) if len(inv) == 1 else
                                    f"{min(inv)}+{len(inv) - 1}") for inv in sim.game.inventory]
    assert list(labels[:, 0]) == expected
    assert all(labels[r, 0] == "" for r in failed)
    assert any(kept[r, 0] != "" for r in failed)  # without the failures the replay differs


def test_events_keep_the_order_the_engine_logged_them(rec, sim):
    """Games at one instant are in the game's order (an SQL ORDER BY t may shuffle ties:
    a hearer's success then failure would replay as failure then success)."""
    games = pd.DataFrame(sim.speaking.table())
    ev = {c: decode_column(rec["chunk"], "ev", c) for c in ("t", "a", "b", "w", "op")}
    played = ev["op"] >= 1
    assert np.array_equal(ev["b"][played], games.hearer)
    assert np.array_equal(ev["a"][played], games.speaker)
    assert np.array_equal(ev["w"][played], games.word)
    assert (games.t.duplicated()).sum() > 10  # ties there are
    com = sim.commitments.events
    assert decode_column(rec["chunk"], "com", "robot").tolist() == [e.robot for e in com]


def test_chunk_columns_follow_every_source(rec):
    chunk, snap, seg = rec["chunk"], rec["snapshots"], rec["segments"]
    meta = chunk["meta"]
    assert meta["custom_sources"] and meta["source_epochs"] == source_epochs(rec["run"])
    by_source = np.array(snap.n_by_source.tolist())
    stock = np.array(snap.stock_by_source.tolist())
    assert by_source.shape[1] == 4 and stock.shape[1] == 4
    for k in range(4):
        assert np.array_equal(decode_column(chunk, "snap", f"n_{k + 1}"), by_source[:, k])
        assert np.abs(decode_column(chunk, "snap", f"s_{k + 1}") - stock[:, k]).max() <= 5e-4
    assert np.array_equal(decode_column(chunk, "snap", "n_failed"), snap.n_failed)
    seg = seg.sort_values(["robot", "t0"])
    ks = decode_column(chunk, "seg", "ks").astype(int)
    assert [STATE_CODES[s] for s in seg.state] == (ks >> 1).tolist()
    com = rec["commitment_events"].sort_values("t", kind="stable")
    assert decode_column(chunk, "com", "cause").tolist() == com.cause.map(CAUSES).tolist()
    assert decode_column(chunk, "com", "state").tolist() == com.new_state.map(
        STATE_CODES).tolist()


# ------------------------------------------------------------------ in the browser
@pytest.fixture(scope="module")
def browser():
    from analysis.view.browser import BrowserMissingError, chromium

    try:
        with chromium() as driver:
            yield driver
    except BrowserMissingError as exc:
        pytest.skip(f"headless Chromium unavailable: {exc}")


@pytest.fixture(scope="module")
def page(rec, tmp_path_factory):
    path = tmp_path_factory.mktemp("k3page") / "k3.html"
    path.write_text(page_html(rec["chunk"]))
    return path


def _isolated(drawn: pd.DataFrame, tr: dict, gap: float = 35.0) -> np.ndarray:
    xy = drawn[["px", "py"]].to_numpy()
    dist = np.hypot(*(xy[:, None, :] - xy[None, :, :]).transpose(2, 0, 1))
    np.fill_diagonal(dist, np.inf)
    inside = ((xy[:, 0] > 10) & (xy[:, 0] < tr["width"] - 10) & (xy[:, 1] > 10)
              & (xy[:, 1] < tr["height"] - 10))
    return inside & (dist.min(axis=1) > gap)


def test_robots_are_drawn_where_and_in_the_colour_of_their_source(browser, page, rec):
    open_page(browser, page)
    seg = rec["segments"]
    checked = {}
    for t in (400.0, 555.5, 650.25, 777.0, 900.0, 1150.0):
        browser.execute_script("window.abmView.setTime(arguments[0]);", t)
        drawn, tr = check_frame(browser, seg, t)
        for r in np.flatnonzero(_isolated(drawn, tr) & ~drawn.failed.to_numpy()):
            state = drawn.state[r]
            rgb = canvas_pixel(browser, drawn.px[r], drawn.py[r])
            assert max(abs(a - b) for a, b in zip(rgb, RGB[state], strict=True)) <= 12, (
                t, r, state, rgb)
            checked[state] = checked.get(state, 0) + 1
    assert checked.get("C", 0) >= 3 and checked.get("A", 0) >= 1 and checked.get("U", 0) >= 5


def _disc_pixels(browser, x, y, radius, drawn, tr):
    """Points inside a disc (world x, y, radius) no robot is drawn near: their colours."""
    px, py = browser.execute_script("return window.abmView.toPixel(arguments[0], arguments[1]);",
                                    x, y)
    rr = radius * tr["scale"]
    out = []
    for dx, dy in ((0, 0), (0.6, 0), (-0.6, 0), (0, 0.6), (0, -0.6), (0.4, 0.4), (-0.4, -0.4)):
        qx, qy = px + dx * rr, py + dy * rr
        if np.hypot(drawn.px - qx, drawn.py - qy).min() > 12:
            out.append(canvas_pixel(browser, qx, qy))
    return out


def test_sources_are_drawn_where_and_while_they_are(browser, page, rec):
    open_page(browser, page)
    seg = rec["segments"]
    tint = {k: tuple(round(255 + 0.16 * (c - 255)) for c in RGB[k]) for k in "ABCD"}

    def shows(t, name, x, y, radius):
        browser.execute_script("window.abmView.setTime(arguments[0]);", t)
        drawn, tr = check_frame(browser, seg, t)
        pixels = _disc_pixels(browser, x, y, radius, drawn, tr)
        assert len(pixels) >= 4, (t, name)
        tinted = [max(abs(a - b) for a, b in zip(p, tint[name], strict=True)) <= 6
                  for p in pixels]
        white = [p == (255, 255, 255) for p in pixels]
        assert all(tinted) or all(white), (t, name, pixels)
        return all(tinted)

    assert shows(550.0, "B", 2.5, 0.0, 0.3)
    assert not shows(600.5, "B", 2.5, 0.0, 0.3)  # removed at 600 s
    assert not shows(1100.0, "B", 2.5, 0.0, 0.3)
    assert not shows(650.0, "D", 0.0, -2.5, 0.3)  # added at 700 s
    assert shows(700.5, "D", 0.0, -2.5, 0.3)
    assert shows(799.0, "A", -2.5, 0.0, 0.3)  # moved at 800 s
    assert not shows(800.5, "A", -2.5, 0.0, 0.3)
    assert shows(800.5, "A", -2.0, 1.0, 0.4)
    assert shows(1000.0, "C", 0.0, 2.5, 0.3)
    counts = browser.execute_script("return window.abmView.counts;")
    assert counts["present"] == [True, False, True, True]
    # the counters: one per source, B's greyed once it is gone
    assert browser.find_element("id", "src-2").value_of_css_property("opacity") == "0.45"
    assert browser.find_element("id", "src-3").value_of_css_property("opacity") == "1"


def test_counters_equal_the_snapshots_per_source(browser, page, rec):
    open_page(browser, page)
    rows = quiet_snapshots({"games": rec["games"], "com": rec["commitment_events"],
                            "snap": rec["snapshots"]})
    assert len(rows) > 60
    for row in rows[::-1][::5]:
        browser.execute_script("window.abmView.setTime(arguments[0]);", row.t)
        c = browser.execute_script("return window.abmView.counts;")
        assert c["n_by_source"] == list(row.n_by_source), row.t
        assert (c["n_u"], c["n_failed"], c["n_words"]) == (row.n_u, row.n_failed, row.n_words)
        assert c["stock"] == pytest.approx(list(row.stock_by_source), abs=1e-3)
        assert browser.find_element("id", "n-src-3").text == str(row.n_by_source[2])
        assert browser.find_element("id", "n-failed").text == str(row.n_failed)


def test_word_labels_in_their_sources_ink_and_failed_robots_hold_none(browser, page, rec, db):
    from analysis.render import word_labels

    open_page(browser, page)
    run = rec["run"]
    failed = dict(rec["chunk"]["failed"])
    times = [450.0, 650.0, 1000.0, 1190.0]
    with Store(db, read_only=True) as store:
        expected = word_labels(store, run.run_id, int(run.n_robots), np.array(times), failed)
        source = dict(store.query("SELECT word, source FROM words WHERE run_id = ?",
                                  [run.run_id]).itertuples(index=False))
    ink = {"A": "#0b6b4f", "B": "#a34500"}  # the paper's; C: its colour at 70 %
    ink["C"] = "#" + "".join(f"{round(int(PALETTE[2][i:i + 2], 16) * 0.7):02x}"
                             for i in (1, 3, 5))
    inks = set()
    for k, t in enumerate(times):
        browser.execute_script("window.abmView.setTime(arguments[0]);", t)
        robots = browser.execute_script("return window.abmView.lastFrame;")["robots"]
        assert [r["label"] for r in robots] == list(expected[:, k]), t
        for r in robots:
            if r["failed"]:
                assert r["label"] == "", (t, r)
            if r["label"] and not r["failed"]:
                smallest = int(r["label"].split("+")[0])
                assert r["ink"] == ink.get(source[smallest], r["ink"]), (t, r)
                inks.add(source[smallest])
    assert {"A", "C"} <= inks
    assert any(t >= 500 for t in failed.values())


def test_failed_robots_are_drawn_hollow_and_crossed(browser, page, rec):
    open_page(browser, page)
    failed = dict(rec["chunk"]["failed"])
    browser.execute_script("window.abmView.setTime(499.9);")
    frame = browser.execute_script("return window.abmView.lastFrame;")
    assert not any(r["failed"] for r in frame["robots"])
    seen = 0
    for t in (500.05, 800.0, 1199.0):
        browser.execute_script("window.abmView.setTime(arguments[0]);", t)
        drawn, tr = check_frame(browser, rec["segments"], t)
        assert set(np.flatnonzero(drawn.failed)) == set(failed)
        assert set(drawn.state[drawn.failed]) == {"U"}
        for r in np.flatnonzero(_isolated(drawn, tr) & drawn.failed.to_numpy()):
            centre = canvas_pixel(browser, drawn.px[r], drawn.py[r])  # the cross
            assert max(centre) < 0x70, (t, r, centre)
            seen += 1
        # a failed robot never moves again: where its last segment is
        last = rec["segments"].sort_values("t0").groupby("robot").last()
        for r in np.flatnonzero(drawn.failed):
            assert (drawn.x[r], drawn.y[r]) == pytest.approx((last.x0[r], last.y0[r]), abs=1e-3)
    assert seen >= 2


# ------------------------------------------------------------------ abm render
def test_render_draws_every_source_in_its_colour_and_time(rec):
    from analysis.render import _animate, frame_times, robot_positions

    run, seg = rec["run"], rec["segments"]
    times = frame_times(run, 500.0, 1000.0, 50.0)
    n = int(run.n_robots)
    xs, ys, states = robot_positions(seg, n, times)
    labels = np.full((n, len(times)), "", dtype=object)  # no labels over the dots
    failed = failed_robots(seg)
    fail_t = np.array([failed.get(r, np.inf) for r in range(n)])
    fig = _animate(run, times, xs, ys, states, labels, False, fail_t, None)
    ax = fig.axes[0]
    checked = {}
    for k, t in enumerate(times):
        fig.anim._func(k)
        fig.canvas.draw()
        image = np.asarray(fig.canvas.buffer_rgba())[:, :, :3]
        height = image.shape[0]

        def pixel(x, y, image=image, height=height):
            px, py = ax.transData.transform((x, y))
            return tuple(int(v) for v in image[int(round(height - py)), int(round(px))])

        disp = ax.transData.transform(np.column_stack((xs[:, k], ys[:, k])))
        dist = np.hypot(*(disp[:, None, :] - disp[None, :, :]).transpose(2, 0, 1))
        np.fill_diagonal(dist, np.inf)
        box = ax.get_window_extent()
        inside = ((disp[:, 0] > box.x0 + 5) & (disp[:, 0] < box.x1 - 5)
                  & (disp[:, 1] > box.y0 + 5) & (disp[:, 1] < box.y1 - 5))
        for r in np.flatnonzero((dist.min(axis=1) > 20) & (fail_t > t) & inside):
            rgb = pixel(xs[r, k], ys[r, k])
            assert max(abs(a - b) for a, b in zip(rgb, RGB[states[r, k]], strict=True)) <= 10, (
                t, r, states[r, k], rgb)
            checked[states[r, k]] = checked.get(states[r, k], 0) + 1
        # B's disc: tinted before its removal, gone after (where no robot stands)
        if np.hypot(xs[:, k] - 2.57, ys[:, k] - 0.07).min() > 0.15:
            b = pixel(2.57, 0.07)  # (off the axes' lines through 0)
            assert (b == (255, 255, 255)) == (t >= 600), (t, b)
        if np.hypot(xs[:, k] - 0.07, ys[:, k] + 2.43).min() > 0.15:
            assert (pixel(0.07, -2.43) == (255, 255, 255)) == (t < 700), t
    assert checked.get("C", 0) >= 3
