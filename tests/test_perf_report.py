"""docs/performance.md is rendered from the benchmarks' JSON (abm/perf_report.py): every
number comes from the data, and each target is judged against it."""

from __future__ import annotations

import json

from abm import perf_report


def _scaling(n: int, us: float, kind: str = "engine") -> dict:
    return {"study": "scaling", "kind": kind, "n": n, "t_max": 2000.0, "sim_wall_s": us,
            "sim_cpu_s": us * n * 2000 * 1e-6, "us_per_robot_s": us,
            "peak_rss_bytes": 2**20 * n, "events": 10 * n}


def test_page_from_json_judges_every_target(tmp_path):
    bench = {"machine": "m", "python": "3.11", "results": [
        {"benchmark": "run A", "wall_s_median": 1.0, "wall_s_min": 0.9, "wall_s_max": 1.2,
         "cpu_s_median": 0.5, "events_per_run": 100, "overhead_vs_simpy": 50.0},
        {"benchmark": "K = 5 over 2", "ratio": 1.25, "target": 1.5},
        {"benchmark": "avoidance", "ratio": 7.0, "target": 3.0, "events_ratio": 14.0},
        {"benchmark": "avoidance floor", "ratio": 7.0, "target": 3.0, "events_ratio": 14.0,
         "simpy_floor_ratio": 4.25},
        {"benchmark": "K = 6 over 2", "ratio": 1.4, "target": 1.5, "events_ratio": 1.05},
        {"benchmark": "K = 7 over 2", "ratio": 1.8, "target": 1.5, "events_ratio": 1.2},
        {"benchmark": "paired met", "ratio": 1.2, "ratio_lo": 1.1, "ratio_hi": 1.4,
         "runs": 10, "target": 1.5, "events_ratio": 1.0},
        {"benchmark": "paired undecided", "ratio": 1.45, "ratio_lo": 1.3, "ratio_hi": 1.6,
         "runs": 10, "target": 1.5},
        {"benchmark": "paired above", "ratio": 1.45, "ratio_lo": 1.3, "ratio_hi": 1.6,
         "runs": 6, "target": 1.2},
        {"benchmark": "contacts at N = 50", "ratio": 2.5, "target": None}]}
    scale = {"machine": "m", "python": "3.11", "results": [
        _scaling(50, 4.0), _scaling(1000, 6.4), _scaling(10000, 9.0),
        _scaling(50, 16.0, "stepped"), _scaling(1000, 3.0, "stepped"),
        {"study": "long", "n": 1000, "sim_wall_s": 80.0, "sim_cpu_s": 60.0,
         "peak_rss_bytes": 2**29, "events": 123, "rows": {"games": 456}}]}
    (tmp_path / "bench.json").write_text(json.dumps(bench))
    (tmp_path / "scale.json").write_text(json.dumps(scale))
    doc = perf_report.write_report(tmp_path / "bench.json", tmp_path / "scale.json",
                                   tmp_path / "performance.md")
    text = doc.read_text()
    assert "- K = 5 over 2: x1.25 (target at most x1.5: met)" in text
    assert ("- avoidance: x7.00 (target at most x3: not met; its runs make x14.00 the SimPy "
            "events, so an event costs x0.50 what it costs in the runs compared)") in text
    assert ("- avoidance floor: x7.00 (target at most x3: not met; its runs make x14.00 the "
            "SimPy events, so an event costs x0.50 what it costs in the runs compared; SimPy "
            "alone, a bare timeout loop of as many events, takes x4.2 the run without)") in text
    assert ("- K = 7 over 2: x1.80 (target at most x1.5: not met; its runs make x1.20 the "
            "SimPy events, so an event costs x1.50 what it costs in the runs compared)") in text
    assert "- K = 6 over 2: x1.40 (target at most x1.5: met)\n" in text  # no work note
    assert "- paired met: x1.20 [1.10, 1.40] (10 seeds) (target at most x1.5: met)" in text
    assert ("- paired undecided: x1.45 [1.30, 1.60] (10 seeds) (target at most x1.5: "
            "undecided: the interval holds the target)") in text
    assert "- paired above: x1.45 [1.30, 1.60] (6 seeds) (target at most x1.2: not met)" in text
    assert "| paired met | x1.20 [1.10, 1.40] (10 seeds) | | | |" in text
    assert "contacts at N = 50: x2.50 (target" not in text
    assert "- N = 1000: x1.60 (target at most x1.5: not met)" in text
    assert "- N = 10000: x2.25 (target at most x3: met)" in text
    assert "| 1000 | 80.0 | 60.0 | 0.50 | 123 | 456 | 15 s |" in text
    assert (tmp_path / "performance_scaling.png").stat().st_size > 10_000
    # only what exists is rendered
    text = perf_report.render(None, None, None)
    assert "No benchmark results yet" in text


def test_cost_is_set_against_the_work_of_each_run():
    """Work is events + games + messages; CPU per unit of work and the exponents come from
    the rows, and the verdict follows the fitted exponent."""
    def row(n: int, games: int, cpu: float) -> dict:
        return {"study": "scaling", "kind": "engine", "n": n, "t_max": 100.0, "seed": 0,
                "sim_wall_s": cpu, "sim_cpu_s": cpu, "us_per_robot_s": 1e6 * cpu / (n * 100),
                "peak_rss_bytes": 2**20, "events": 10 * n,
                "rows": {"games": games, "messages": n}}

    assert perf_report.work(row(50, 7, 1.0)) == 500 + 7 + 50
    # work 1000 -> 10000 (x10), CPU x10: the cost follows the work
    rows = [row(50, 450, 1.0), row(500, 4500, 10.0)]
    text = "\n".join(perf_report._work_section(rows))
    assert "| 50 | 450 | 1000 | 0.2000 | 1000.0 |" in text
    assert "| 500 | 4500 | 10000 | 0.2000 | 1000.0 |" in text
    assert "work^1.00" in text and "the cost grows no faster than the work" in text
    # CPU x100 for work x10: it grows faster than the work
    text = "\n".join(perf_report._work_section([row(50, 450, 1.0), row(500, 4500, 100.0)]))
    assert "work^2.00" in text and "the cost grows faster than the work" in text
    assert perf_report._work_section([row(50, 450, 1.0)]) == []  # one N: no fit


def test_the_page_says_where_the_peer_is_cheaper():
    assert perf_report._versus_peer({50: [1.0], 1000: [4.0]}, {50: [7.0], 1000: [2.0]}) == [
        "The peer's CPU over the engine's: x7.00 at N = 50, x0.50 at N = 1000. From N = 1000 "
        "on the time-stepped peer is the cheaper: stepping spreads the cost of each numpy "
        "call over the whole swarm, so a robot costs it less as N grows, while the engine "
        "pays for each event and game in Python and keeps every game as a row; the peer "
        "keeps counters only.", ""]
    assert perf_report._versus_peer({50: [1.0]}, {50: [7.0]}) == [
        "The peer's CPU over the engine's: x7.00 at N = 50.", ""]
    assert perf_report._versus_peer({50: [1.0]}, {}) == []


def test_the_similar_arena_rows_get_their_own_table_and_ratios():
    def row(n: int, us: float) -> dict:
        cpu = us * n * 100 * 1e-6
        return {"study": "similar", "kind": "engine", "n": n, "t_max": 100.0, "seed": 0,
                "sim_cpu_s": cpu, "us_per_robot_s": us, "events": 2 * n,
                "rows": {"games": n, "messages": n}}

    text = "\n".join(perf_report._similar_section([row(50, 2.0), row(1000, 2.4)]))
    assert "| 50 | 0.01 | 2.00 | 0.0400 | 50.0 |" in text
    assert "CPU per robot-second against N = 50 on this arena: x1.20 at N = 1000." in text
    assert "a unit of work costs x1.20" in text  # the same work per robot, dearer
    text = "\n".join(perf_report._similar_section([row(50, 2.0), row(1000, 2.1)]))
    assert "a unit of work costs" not in text  # x1.05: no claim
    assert perf_report._similar_section([]) == []
