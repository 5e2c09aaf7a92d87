"""``python -m analysis.view --bench`` / ``--screenshot docs/view.png``.

--bench: simulates a 12000 s run of 50 robots (spatial game, P_s = 0.002, no stop at
convergence, trajectories and contacts recorded), writes its page with and without the
contacts, and measures in headless Chromium the time to the first frame, the frame rate
while playing (requestAnimationFrame callbacks and frames drawn over a few seconds) and
the cost of one frame; prints a table and writes results/view_bench.json.

--screenshot: the view of one run (default: the demo's replay run, simulated into a
temporary database) at one instant, as a PNG; with --sources, of a run of three sources
whose B is removed, D added and A moved, with stocks and failures (docs/view_sources.png).
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

BENCH_RUN = {"experiment": "view_bench", "game": "spatial", "p_s": 0.002, "p_sigma": 0.1,
             "stop_at_convergence": False, "record_trajectories": True,
             "record_contacts": True}

# three sources, B removed, D added, A moved; stocks that deplete; 5 robots fail at 500 s
SOURCES_RUN = {
    "experiment": "k3", "game": "spatial", "p_s": 0.002, "t_max": 1200.0,
    "stop_at_convergence": False, "record_trajectories": True,
    "sources": [[-2.5, 0.0, 0.3], [2.5, 0.0, 0.3], [0.0, 2.5, 0.3]],
    "source_events": [{"t": 600.0, "action": "remove", "source": "B"},
                      {"t": 700.0, "action": "add", "x": 0.0, "y": -2.5, "radius": 0.3},
                      {"t": 800.0, "action": "move", "source": "A", "x": -2.0, "y": 1.0,
                       "radius": 0.4}],
    "source_capacity": 50.0, "source_regrowth": 0.05, "failure_fraction": 0.1,
    "failure_at": 500.0,
}

# counts requestAnimationFrame callbacks and the view's drawn frames for `seconds`
MEASURE_JS = """
var seconds = arguments[0], done = arguments[arguments.length - 1];
var view = window.abmView.view, stamps = [];
var drawn0 = view.stats.drawn, ms0 = view.stats.drawMs;
function frame(now) {
  stamps.push(now);
  if (now - stamps[0] < seconds * 1000) { requestAnimationFrame(frame); return; }
  var gaps = [];
  for (var i = 1; i < stamps.length; i++) gaps.push(stamps[i] - stamps[i - 1]);
  gaps.sort(function (a, b) { return a - b; });
  var drawn = view.stats.drawn - drawn0;
  done({ callbacks: stamps.length - 1, seconds: (now - stamps[0]) / 1000, drawn: drawn,
         draw_ms_mean: (view.stats.drawMs - ms0) / Math.max(drawn, 1),
         gap_ms_median: gaps[gaps.length >> 1], gap_ms_p95: gaps[Math.floor(gaps.length * 0.95)],
         gap_ms_max: gaps[gaps.length - 1] });
}
requestAnimationFrame(frame);
"""

# the cost of a frame without the display's pacing: many frames drawn back to back
CAPACITY_JS = """
var n = arguments[0], view = window.abmView.view, t = 300, started = performance.now();
for (var i = 0; i < n; i++) { view.setTime(t); view.draw(); t += 50 / 60; }
return (performance.now() - started) / n;
"""


def _simulate(db: Path, spec: dict[str, Any]) -> str:
    from abm.config import build_experiment
    from abm.sweep import sweep

    exp = build_experiment(dict(spec), spec["experiment"], seeds=1)
    sweep(exp.run_specs(), db, progress=False)
    return exp.run_specs()[0].run_id


def _load(driver, url: str) -> dict[str, float]:
    from analysis.view.browser import wait_ready

    driver.get("about:blank")
    started = time.perf_counter()
    driver.get(url)
    wait_ready(driver, timeout=60)
    wall = time.perf_counter() - started
    stats = driver.execute_script("return window.abmView.stats;")
    return {"first_frame_ms": stats["firstFrameMs"], "decode_ms": stats["decodeMs"],
            "wall_to_ready_s": wall}


def _set_toggles(driver, **on: bool) -> None:
    for name, value in on.items():
        driver.execute_script(
            "var b = document.getElementById('show-' + arguments[0]);"
            "if (b.checked !== arguments[1]) b.click();", name, value)


def bench(out: Path, seconds: float = 5.0, repeats: int = 3) -> dict[str, Any]:
    import duckdb

    from analysis.view import write_view
    from analysis.view.browser import chromium

    results: dict[str, Any] = {"run": BENCH_RUN, "pages": {}}
    with tempfile.TemporaryDirectory(prefix="abm-view-bench-") as tmp:
        db = Path(tmp) / "bench.duckdb"
        started = time.perf_counter()
        run_id = _simulate(db, BENCH_RUN)
        results["simulate_s"] = time.perf_counter() - started
        con = duckdb.connect(str(db), read_only=True)
        counts = {t: con.execute(f"SELECT count(*) FROM {t}").fetchone()[0]
                  for t in ("segments", "games", "contacts", "snapshots")}
        results["rows"] = counts
        pages = {}
        for name, contacts in (("with contacts", True), ("without contacts", False)):
            path = Path(tmp) / f"{name.replace(' ', '_')}.html"
            started = time.perf_counter()
            write_view(con, run_id, path, contacts=contacts)
            pages[name] = path
            results["pages"][name] = {"build_s": time.perf_counter() - started,
                                      "bytes": path.stat().st_size}
        con.close()
        with chromium(width=1200, height=1000) as driver:
            results["browser"] = driver.capabilities.get("browserVersion")
            for name, path in pages.items():
                entry = results["pages"][name]
                loads = [_load(driver, path.as_uri()) for _ in range(repeats)]
                entry["first_frame_ms"] = statistics.median(x["first_frame_ms"] for x in loads)
                entry["decode_ms"] = statistics.median(x["decode_ms"] for x in loads)
                entry["wall_to_ready_s"] = statistics.median(x["wall_to_ready_s"] for x in loads)
                entry["loads"] = loads
                for label, toggles in (
                        ("default", {"range": False, "contacts": False}),
                        ("everything on", {"range": True, "contacts": True, "games": True,
                                           "labels": True})):
                    _set_toggles(driver, **toggles)
                    driver.execute_script("window.abmView.setTime(300);"
                                          "window.abmView.setSpeed(50); window.abmView.play();")
                    m = driver.execute_async_script(MEASURE_JS, seconds)
                    driver.execute_script("window.abmView.pause();")
                    m["fps"] = m["callbacks"] / m["seconds"]
                    m["drawn_per_s"] = m["drawn"] / m["seconds"]
                    m["capacity_ms_per_frame"] = driver.execute_script(CAPACITY_JS, 600)
                    entry[label] = m
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(results, indent=2))
    return results


def print_bench(r: dict[str, Any]) -> None:
    rows = r["rows"]
    print(f"run: 12000 s, 50 robots, spatial game, P_s = 0.002 ({rows['segments']} segments, "
          f"{rows['games']} games, {rows['contacts']} contacts); simulated in "
          f"{r['simulate_s']:.1f} s; headless Chromium {r.get('browser')}")
    print("| page | HTML | build (Python) | first frame | decode | get() to drawn | "
          "fps playing (drawn/s) | fps, everything on | one frame (capacity) |")
    print("|---|---|---|---|---|---|---|---|---|")
    for name, p in r["pages"].items():
        d, e = p["default"], p["everything on"]
        print(f"| {name} | {p['bytes'] / 1e6:.2f} MB | {p['build_s']:.2f} s | "
              f"{p['first_frame_ms']:.0f} ms | {p['decode_ms']:.0f} ms | "
              f"{p['wall_to_ready_s']:.2f} s | "
              f"{d['fps']:.1f} ({d['drawn_per_s']:.1f}) | {e['fps']:.1f} ({e['drawn_per_s']:.1f})"
              f" | {d['capacity_ms_per_frame']:.2f} ms ({1000 / d['capacity_ms_per_frame']:.0f}"
              f" fps); everything on {e['capacity_ms_per_frame']:.2f} ms |")
    print("first frame: performance.now() at the first drawn frame (ms from navigation "
          "start), median of 3 loads; get() to drawn: the same seen from Python (selenium's "
          "get until the page reports its first frame); fps: requestAnimationFrame callbacks "
          "per second while playing at 50x (headless Chromium paces them at 60 Hz); "
          "capacity: 600 frames drawn back to back")


def screenshot(out: Path, db: str | None = None, run: str | None = None, t: float = 650.0,
               width: int = 1140, height: int = 990, sources: bool = False) -> Path:
    import duckdb

    from analysis.view import write_view
    from analysis.view.browser import chromium, wait_ready

    with tempfile.TemporaryDirectory(prefix="abm-view-shot-") as tmp:
        if db is None and sources:
            db = str(Path(tmp) / "sources.duckdb")
            run = _simulate(Path(db), dict(SOURCES_RUN))
        elif db is None:
            import yaml

            spec = yaml.safe_load(Path("configs/demo_replay.yaml").read_text())
            spec.pop("seeds", None)
            db = str(Path(tmp) / "demo_replay.duckdb")
            run = _simulate(Path(db), spec)
        con = duckdb.connect(db, read_only=True)
        page = write_view(con, run, Path(tmp) / "view.html")
        con.close()
        with chromium(width=width, height=height) as driver:
            driver.get(page.as_uri())
            wait_ready(driver)
            driver.execute_script("window.abmView.pause(); window.abmView.setTime(arguments[0]);",
                                  t)
            _set_toggles(driver, contacts=True)
            driver.execute_script("window.abmView.setTime(arguments[0]);", t)
            time.sleep(0.2)
            out.parent.mkdir(parents=True, exist_ok=True)
            out.write_bytes(driver.get_screenshot_as_png())
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m analysis.view", description=__doc__)
    parser.add_argument("--bench", action="store_true", help="measure the page (see above)")
    parser.add_argument("--bench-out", default="results/view_bench.json")
    parser.add_argument("--seconds", type=float, default=5.0,
                        help="--bench: seconds of playing per measurement")
    parser.add_argument("--screenshot", metavar="PNG", help="write a screenshot of the view")
    parser.add_argument("--db", help="--screenshot: database (default: simulate the demo run)")
    parser.add_argument("--run", help="--screenshot: run id")
    parser.add_argument("--t", type=float, default=None,
                        help="--screenshot: the instant (default 650 s; --sources: 850 s)")
    parser.add_argument("--sources", action="store_true",
                        help="--screenshot: of a run of three sources that change (see above)")
    args = parser.parse_args(argv)
    from analysis.view.browser import BrowserMissingError

    try:
        if args.bench:
            print_bench(bench(Path(args.bench_out), seconds=args.seconds))
            print(f"wrote {args.bench_out}")
        if args.screenshot:
            t = args.t if args.t is not None else (850.0 if args.sources else 650.0)
            size = {"height": 1290} if args.sources else {}
            print(screenshot(Path(args.screenshot), args.db, args.run, t,
                             sources=args.sources, **size))
    except BrowserMissingError as exc:
        print(f"python -m analysis.view: error: {exc}", file=sys.stderr)
        return 2
    if not (args.bench or args.screenshot):
        parser.print_help()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
