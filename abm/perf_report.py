"""``docs/performance.md`` from the benchmarks' JSON results (never typed by hand).

``make bench`` writes ``docs/bench/bench.json`` and ``make bench-scale`` writes
``docs/bench/bench_scale.json``; each then calls ``write_report``, which renders whatever of
the two exists into the page and draws its figure (wall time and peak memory against N,
log-log, with fitted exponents, for this engine and the time-stepped numpy peer).
"""

from __future__ import annotations

import json
import math
import statistics
from pathlib import Path

# relative to the checkout's root, where make runs the benchmarks
BENCH = Path("docs/bench/bench.json")
SCALE = Path("docs/bench/bench_scale.json")
DOC = Path("docs/performance.md")


def _load(path: Path) -> dict | None:
    return json.loads(path.read_text()) if path.is_file() else None


def _by_size(rows: list[dict], kind: str, key: str,
             study: str = "scaling") -> dict[int, list[float]]:
    out: dict[int, list[float]] = {}
    for r in rows:
        if r.get("study") == study and r["kind"] == kind:
            out.setdefault(r["n"], []).append(r[key])
    return dict(sorted(out.items()))


def work(row: dict) -> int:
    """A run's units of work: its SimPy events plus the games played and the messages
    read (one speaking event serves every hearer of its step, one game each)."""
    rows = row.get("rows", {})
    return row["events"] + rows.get("games", 0) + rows.get("messages", 0)


def _with_work(rows: list[dict]) -> list[dict]:
    """Engine rows with their work, CPU per unit of work and work per robot-second."""
    out = []
    for r in rows:
        if r.get("kind") == "engine" and "events" in r:
            w = work(r)
            out.append({**r, "work": w, "us_per_work": 1e6 * r["sim_cpu_s"] / w,
                        "work_per_robot_s": w / (r["n"] * r["t_max"]),
                        "games": r.get("rows", {}).get("games", 0)})
    return out


def _spread(values: list[float], fmt: str = "{:.2f}") -> str:
    med = statistics.median(values)
    if len(values) == 1:
        return fmt.format(med)
    return f"{fmt.format(med)} ({fmt.format(min(values))} to {fmt.format(max(values))})"


def _figure(rows: list[dict], out: Path) -> dict[str, float]:
    """Wall time and peak memory against N, log-log; returns the fitted exponents."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from abm.bench_scale import fit_exponent

    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2))
    slopes = {}
    for kind, label, marker, colour in (("engine", "this engine (events)", "o", "C0"),
                                        ("stepped", "time-stepped numpy peer", "s", "C3")):
        for ax, key, scale, what, line in (
                (axes[0], "sim_wall_s", 1.0, "wall", "-"),
                (axes[0], "sim_cpu_s", 1.0, "CPU", ":"),
                (axes[1], "peak_rss_bytes", 2.0**-20, "memory", "-")):
            data = _by_size(rows, kind, key)
            if len(data) < 2:
                continue
            ns = list(data)
            med = [statistics.median(v) * scale for v in data.values()]
            slope = fit_exponent(ns, med)
            slopes[f"{kind} {what}"] = slope
            ax.loglog(ns, med, marker + line, color=colour,
                      label=f"{label}, {what}: N^{slope:.2f}")
            ax.set_xlabel("robots N")
    axes[0].set_ylabel("seconds per run")
    axes[1].set_ylabel("peak resident memory (MiB)")
    t_max = next((r["t_max"] for r in rows if r.get("study") == "scaling"), 0)
    axes[0].set_title(f"cost of a {t_max:.0f} s run (scaled arena)")
    axes[1].set_title("peak resident memory, records written")
    for ax in axes:
        ax.grid(True, which="both", alpha=0.3)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return slopes


def _similar_section(rows: list[dict]) -> list[str]:
    """The engine on the similar arena, where a robot's work per second is the paper's."""
    similar = _with_work(rows)
    by = {k: _by_size(similar, "engine", k, "similar") for k in
          ("sim_cpu_s", "us_per_robot_s", "work_per_robot_s", "us_per_work")}
    if not by["sim_cpu_s"]:
        return []
    lines = ["On the similar arena (`arena_scale: similar`, docs/model.md §1.1: every length "
             "and the speed times k, so that the crowding, and a robot's work per second, "
             "stay the paper's), the same runs cost:", "",
             "| N | engine CPU (s) | CPU per robot-second (µs) | work per robot-second | "
             "CPU per unit of work (µs) |", "|---|---|---|---|---|"]
    for n in sorted(by["sim_cpu_s"]):
        lines.append(f"| {n} | {_spread(by['sim_cpu_s'][n])} | "
                     f"{_spread(by['us_per_robot_s'][n])} | "
                     f"{_spread(by['work_per_robot_s'][n], '{:.4f}')} | "
                     f"{_spread(by['us_per_work'][n], '{:.1f}')} |")
    per = by["us_per_robot_s"]
    if 50 in per and len(per) > 1:
        base = statistics.median(per[50])
        ratios = ", ".join(f"x{statistics.median(per[n]) / base:.2f} at N = {n}"
                           for n in sorted(per) if n != 50)
        lines += ["", f"CPU per robot-second against N = 50 on this arena: {ratios}. The "
                  "targets are judged on the scaled arena, as the issue set them."]
        top = max(per)
        work = statistics.median(by["work_per_robot_s"][top]) / statistics.median(
            by["work_per_robot_s"][50])
        unit = statistics.median(by["us_per_work"][top]) / statistics.median(
            by["us_per_work"][50])
        if abs(work - 1.0) < 0.15 and unit > 1.15:
            lines[-1] += (f" Here a robot's work per second at N = {top} is within "
                          f"{100 * abs(work - 1.0):.0f} % of N = 50's, and yet a unit of work "
                          f"costs x{unit:.2f}: at a fixed work per robot the engine's cost per "
                          "robot still grows with N. A profile finds every Python-level call "
                          "dearer in the larger swarm, SimPy's event loop and the random "
                          "streams included, not one algorithm whose cost grows with N; this "
                          f"points to the memory hierarchy (the working set of {top} "
                          "robots' processes, streams and plans outgrows the processor's "
                          "caches), which no change within this design has shrunk.")
    return [*lines, ""]


def _versus_peer(engine: dict[int, list[float]], peer: dict[int, list[float]]) -> list[str]:
    """Where the engine is the cheaper of the two, and where the peer is (median CPU)."""
    ratio = {n: statistics.median(peer[n]) / statistics.median(engine[n])
             for n in engine if n in peer}
    if not ratio:
        return []
    text = ", ".join(f"x{r:.2f} at N = {n}" for n, r in ratio.items())
    losing = [n for n, r in ratio.items() if r < 1.0]
    line = f"The peer's CPU over the engine's: {text}."
    if losing:
        line += (f" From N = {min(losing)} on the time-stepped peer is the cheaper: stepping "
                 "spreads the cost of each numpy call over the whole swarm, so a robot "
                 "costs it less as N grows, while the engine pays for each event and game "
                 "in Python and keeps every game as a row; the peer keeps counters only.")
    return [line, ""]


def _work_section(rows: list[dict]) -> list[str]:
    """The cost against the work the model does, which grows faster than N here."""
    from abm.bench_scale import fit_exponent

    scaling = [r for r in _with_work(rows) if r.get("study") == "scaling"]
    eng = {k: _by_size(scaling, "engine", k) for k in
           ("games", "work", "work_per_robot_s", "us_per_work", "sim_cpu_s")}
    if len(eng["work"]) < 2:
        return []
    lines = ["The work of a run grows faster than N on the scaled arena: robots crowd into "
             "the nest as N grows (docs/model.md §1.1, docs/results_scale.md \"Where the "
             "robots are\"), so a broadcast has more hearers and a robot plays more games "
             "per second. Counting a run's work as its events plus its games and messages "
             "read (the rows of `games` and `messages`):", "",
             "| N | games | work (events + games + messages) | work per robot-second | "
             "engine CPU per unit of work (µs) |", "|---|---|---|---|---|"]
    for n in eng["work"]:
        lines.append(f"| {n} | {_spread(eng['games'][n], '{:.0f}')} | "
                     f"{_spread(eng['work'][n], '{:.0f}')} | "
                     f"{_spread(eng['work_per_robot_s'][n], '{:.4f}')} | "
                     f"{_spread(eng['us_per_work'][n], '{:.1f}')} |")
    ws = [r["work"] for r in scaling]
    cpu = [r["sim_cpu_s"] for r in scaling]
    ns = [r["n"] for r in scaling]
    k = fit_exponent(ws, cpu)
    verdict = ("on this arena the cost grows no faster than the work" if k <= 1.1 else
               "the cost grows faster than the work")
    lines += ["", f"Over these runs the work grows as N^{fit_exponent(ns, ws):.2f} and the "
              f"engine's CPU as N^{fit_exponent(ns, cpu):.2f}, that is as work^{k:.2f} "
              f"(least squares on every run, log-log): {verdict}. The targets below are per "
              "robot-second, as the issue set them, so they count the extra games of a "
              "crowded nest as cost.", ""]
    return lines


def _ratio_text(r: dict) -> str:
    """'1.63' or, for a ratio paired by seed, '1.63 [1.50, 1.71] (10 seeds)'."""
    text = f"{r['ratio']:.2f}"
    if r.get("ratio_lo") is not None and math.isfinite(r["ratio_lo"]):
        text += f" [{r['ratio_lo']:.2f}, {r['ratio_hi']:.2f}] ({r['runs']} seeds)"
    return text


def _ratio_verdict(r: dict) -> str:
    """A ratio against its target: met or not met when its interval lies on one side
    (the point estimate when it has none), undecided when the interval holds the target."""
    target = r["target"]
    lo, hi = r.get("ratio_lo"), r.get("ratio_hi")
    if lo is None or not math.isfinite(lo):  # no interval: the point estimate decides
        lo = hi = r["ratio"]
    verdict = ("met" if hi <= target else "not met" if lo > target
               else "undecided: the interval holds the target")
    work = ""
    if r.get("events_ratio", 1.0) > 1.1:  # the option adds events, not only cost per event
        work = (f"; its runs make x{r['events_ratio']:.2f} the SimPy events, so an event "
                f"costs x{r['ratio'] / r['events_ratio']:.2f} what it costs in the runs "
                "compared")
    if "simpy_floor_ratio" in r:  # what SimPy alone needs for the option's events
        work += (f"; SimPy alone, a bare timeout loop of as many events, takes "
                 f"x{r['simpy_floor_ratio']:.1f} the run without")
    return (f"- {r['benchmark']}: x{_ratio_text(r)} (target at most x{target:g}: "
            f"{verdict}{work})")


def render(bench: dict | None, scale: dict | None, figure: Path | None) -> str:
    """The page's markdown."""
    lines = ["# Performance", "",
             "Generated by `make bench` and `make bench-scale` (abm/perf_report.py) from "
             "`docs/bench/bench.json` and `docs/bench/bench_scale.json`: do not edit by hand. "
             "The machine has 2 cores shared with other work, so CPU seconds "
             "(`time.process_time`) are given beside wall-clock seconds; figures are medians "
             "with their range over the repeats.", ""]
    if scale:
        rows = scale["results"]
        lines += [f"## Scaling with N ({scale['machine']}, Python {scale['python']})", "",
                  "One run per row and repeat: the spatial naming game at P_s = 0.001 without "
                  "stop at convergence on the scaled arena (`arena_scale: density`, "
                  "docs/model.md §1.1), tables written to DuckDB, each run in a fresh "
                  "process (its own peak memory). The time-stepped peer (abm/bench_stepped.py) "
                  "advances every robot every 0.1 s with numpy arrays and finds neighbours "
                  "by distances to all robots.", "",
                  "| N | engine wall (s) | engine CPU (s) | engine CPU per robot-second (µs) "
                  "| engine peak memory (MiB) | events | stepped CPU (s) | stepped CPU per "
                  "robot-second (µs) | stepped peak memory (MiB) |",
                  "|---|---|---|---|---|---|---|---|---|"]
        eng = {k: _by_size(rows, "engine", k) for k in
               ("sim_wall_s", "sim_cpu_s", "us_per_robot_s", "peak_rss_bytes", "events")}
        stp = {k: _by_size(rows, "stepped", k) for k in
               ("sim_cpu_s", "us_per_robot_s", "peak_rss_bytes")}
        for n in eng["sim_cpu_s"]:
            def cell(d, k=n, f="{:.2f}", scale=1.0):
                return _spread([v * scale for v in d[k]], f) if k in d else "-"
            lines.append(
                f"| {n} | {cell(eng['sim_wall_s'])} | {cell(eng['sim_cpu_s'])} | "
                f"{cell(eng['us_per_robot_s'])} | "
                f"{cell(eng['peak_rss_bytes'], f='{:.0f}', scale=2**-20)} | "
                f"{cell(eng['events'], f='{:.0f}')} | {cell(stp['sim_cpu_s'])} | "
                f"{cell(stp['us_per_robot_s'])} | "
                f"{cell(stp['peak_rss_bytes'], f='{:.0f}', scale=2**-20)} |")
        lines.append("")
        if figure is not None:
            slopes = _figure(rows, figure)
            lines += [f"![cost and memory against N]({figure.name})", "",
                      "Fitted exponents (least squares of log median on log N): " + ", ".join(
                          f"{k} N^{v:.2f}" for k, v in slopes.items()) + ". An exponent of 1 "
                      "is a flat cost per robot. Wall-clock seconds carry the machine's load "
                      "at the time of each run (other sessions' simulations share the 2 "
                      "cores); CPU seconds depend on it less, though a saturated machine "
                      "still inflates them (up to about 2x here). The engine's process also "
                      "holds the store's libraries (DuckDB, pandas, pyarrow) and Numba with "
                      "the compiled loops (abm/compiled.py) before the first robot; the "
                      "peer's process loads the configuration, and with it the engine's "
                      "modules and Numba, but its arrays are numpy's alone.", ""]
        lines += _versus_peer(eng["sim_cpu_s"], stp["sim_cpu_s"])
        lines += _work_section(rows)
        lines += _similar_section(rows)
        per = eng["us_per_robot_s"]
        if 50 in per:
            base = statistics.median(per[50])
            lines += ["Targets (CPU per simulated robot-second against N = 50, "
                      f"{statistics.median(per[50]):.2f} µs):", ""]
            for n, target in ((1000, 1.5), (10000, 3.0)):
                if n in per:
                    ratio = statistics.median(per[n]) / base
                    lines.append(f"- N = {n}: x{ratio:.2f} (target at most x{target:g}: "
                                 f"{'met' if ratio <= target else 'not met'})")
            lines.append("")
        long_rows = [r for r in rows if r.get("study") == "long"]
        if long_rows:
            lines += ["Long runs (12000 s, the same configuration):", "",
                      "| N | wall (s) | CPU (s) | peak memory (GiB) | events | games | target |",
                      "|---|---|---|---|---|---|---|"]
            for r in long_rows:
                target = {1000: "15 s", 10000: "180 s, 4 GiB"}.get(r["n"], "")
                lines.append(f"| {r['n']} | {r['sim_wall_s']:.1f} | {r['sim_cpu_s']:.1f} | "
                             f"{r['peak_rss_bytes'] / 2**30:.2f} | {r['events']} | "
                             f"{r['rows'].get('games', 0)} | {target} |")
            lines.append("")
    if bench:
        lines += [f"## `make bench` ({bench['machine']}, Python {bench['python']})", "",
                  "| benchmark | wall (s) median (min to max) | CPU (s) median | events | "
                  "overhead over SimPy |", "|---|---|---|---|---|"]
        verdicts: list[str] = []
        for r in bench["results"]:
            if "wall_s_median" in r:
                cpu = f"{r['cpu_s_median']:.3f}" if "cpu_s_median" in r else "-"
                lines.append(f"| {r['benchmark']} | {r['wall_s_median']:.3f} "
                             f"({r['wall_s_min']:.3f} to {r['wall_s_max']:.3f}) | {cpu} | "
                             f"{r['events_per_run']:.0f} | x{r['overhead_vs_simpy']:.0f} |")
            elif "ratio" in r:
                lines.append(f"| {r['benchmark']} | x{_ratio_text(r)} | | | |")
                if r.get("target"):
                    verdicts.append(_ratio_verdict(r))
            elif "wall_s" in r:
                lines.append(f"| {r['benchmark']} | {r['wall_s']:.1f} | | | |")
            elif "speedup" in r:
                lines.append(f"| {r['benchmark']} | 1 worker {r['wall_s_1_worker']:.1f}, "
                             f"2 workers {r['wall_s_2_workers']:.1f} | | | "
                             f"speed-up x{r['speedup']:.2f} |")
        lines.append("")
        if verdicts:
            lines += ["Targets (CPU ratios over the same seeds; a ratio paired by seed has "
                      "its 95 % interval, from order statistics of the per-seed ratios, each "
                      "seed's two runs measured one after the other):", "", *verdicts, ""]
    lines += [
        "## How the cost follows the work", "",
        "- Neighbour queries (the hearers of a speaker, the senders near a reader in the "
        "nest, the nest's readers under `per_step`, collision-avoidance candidates) ask the "
        "swarm's spatial index (`Swarm.near`, abm/spatial.py): a cell grid of the robots' "
        "positions at an instant, reused for a second of simulated time with a margin of "
        "the fastest planned speed times the time since, so that it always holds every "
        "robot in range; the caller's exact test on the candidates decides, so a query "
        "gives exactly what a scan of all robots gives. Below 150 robots a scan of all is "
        "cheaper and is used.",
        "- Through the index, a speaking step and a nest read are one compiled call each "
        "(`compiled.step_hearers`, `compiled.nest_senders`): the speakers' or the reader's "
        "positions, the grid's candidates around them and the exact tests, without the "
        "Python between four calls; the grid is rebuilt by a counting sort over the cells "
        "the robots span (`compiled.cell_sort`), the same order as a stable sort.",
        "- Positions are evaluated only for the robots a query needs "
        "(`Swarm.positions(t, robots)`, `Swarm.position(r, t)`), each robot keeping its "
        "active plan slot and its segment from its last query (`Swarm._cur`), so an event "
        "touches its own robots' rows and a query of the whole swarm gathers nothing.",
        "- The per-event loops over a few dozen numbers (refreshing and evaluating the "
        "queried robots' segments, a robot's pose, installing a plan, a speaking step's "
        "receptions, a nest reader's senders, the cell grid's few-point queries, the "
        "census of a snapshot, a random walk's rows and its first entry into an area, a "
        "committed robot's chained loop plan and its entries into its source) are "
        "compiled with Numba (abm/compiled.py): a numpy call costs about a microsecond "
        "whatever its size, and these loops made dozens of them per event. Each computes "
        "the same IEEE operations in the same order as the Python or numpy form it "
        "replaced, which stays as the reference the tests compare it with (or, for the "
        "receptions, the all-pairs matrix the tests build), so every run is the same to "
        "the bit (the golden baseline is unchanged by them).",
        "- Sines, cosines, tangents, arctangents and powers are the C library's, one call "
        "per value, in compiled loops (`compiled.cos_sin`, `wrapped_cauchy`, "
        "`stable_variates`): numpy's own loops for them use a vector library on AVX-512 "
        "processors and differ there in the last bit, so a seed gave other runs on "
        "another machine (docs/model.md §11).",
        "- A speaking step due before every scheduled event is taken at once, the clock "
        "moved to it, without a SimPy timeout (`Speaking.loop`): SimPy would have handled "
        "nothing in between, so the order of everything is the same; the run's "
        "`n_events` counts these steps as the events they replace.",
        "- In a swarm of at most 150 robots under the default options, a step of one "
        "speaker and the one-speaker steps due after it and before the next event are "
        "drawn together and their receptions found in one compiled call "
        "(`Speaking._batch`, `compiled.lone_receptions`): a one-speaker step draws "
        "nothing more from the speaking stream, and nothing moves or changes state "
        "between them, so the draws, the games and their order are those of the steps "
        "taken one by one (the tests compare the two to the bit); a step of several "
        "speakers, and the steps of a run stopped in a batch, go one by one.",
        "- Python's cyclic garbage collector is paused while a run is built, simulated and "
        "tabled (`abm.simulation.collector_paused`): its passes over the long-lived "
        "objects (plans, random-draw buffers, one process per robot) took about a quarter "
        "of a 10000-robot run and found nothing; reference counting frees everything as "
        "usual, and the few hundred objects in cycles a run makes are collected at its end.",
        "- The scalar hot paths (target points, a trip's source entries, the chained loop "
        "plan's waypoints and leg lengths) work in plain floats (`motion.go_via_rows`, "
        "`Arena.discs`), not numpy scalars or rows.",
        "- The speaking steps and their speakers are drawn ahead in one compiled loop "
        "(`compiled.speaking_draws`), up to the first step of several speakers: only such a "
        "step's receptions draw from the speaking stream again (which speaker a robot that "
        "hears several hears). The loop draws from the run's own numpy generator, through "
        "Numba's `Generator.binomial` and `integers`, which are numpy's algorithms on the "
        "same bit generator, and from the speaking stream's buffer of uniforms "
        "(`streams.SharedUniforms`, the blocks of `Uniforms` in an array), so the steps, "
        "the speakers and the stream are those of the steps drawn one by one (the tests "
        "compare the two, and the generator's state after each step of several speakers).",
        "- The category game's one-speaker steps due before the next event are played in "
        "compiled code (`Speaking._lone_loop`, `CategoryGame.lone_steps`, "
        "`compiled.category_lone_steps`): the steps drawn ahead stay in arrays and a batch "
        "is a slice of them, found by bisection; the speaker's message, each game on one "
        "matching category (success, failure, a collapse), the counts behind convergence "
        "and the categories table are computed on the game's arrays (`CategoryArrays`), "
        "and the games go to the log's columns in one more compiled call "
        "(`compiled.lone_games_log`). A game that creates or merges categories, under 1 % "
        "of them, is played by `CategoryGame.hear` in Python: its sums of distances take "
        "Python's `math.hypot`, from which the C library's differs in the last bit in "
        "about 0.6 % of cases. The game's uniforms are drawn a block ahead of need "
        "(`streams.AheadUniforms`; nothing else draws from its generator, so the values "
        "are the same), because a numpy generator passed to a compiled function costs "
        "about 25 us a call. The steps of several speakers hear through "
        "`CategoryGame.hear_each`, the same compiled games. The tests compare all of it "
        "with every step and game played one by one in Python, table for table.",
        "- A committed robot's chained loop plan (its rounds to the source and back until "
        "the first nest visit that reads) is drawn and turned into segments in one "
        "compiled call (`compiled.loop_rounds`): the visit points and the nest stream's "
        "read draws are drawn ahead into arrays (`streams.AheadDiscPoints`, "
        "`streams.AheadUniforms`: nothing else draws from those generators, so the values "
        "are the same), the legs' lengths are Python's `math.hypot` computed in compiled "
        "code (`compiled.py_hypot`, CPython's algorithm, equal to it on tens of millions of "
        "pairs in the tests), and the rows and source entries are `go_via`'s and "
        "`segment_entries`'. The Python rounds stay for `visit: depth` and "
        "`nest_dwell_s`, and as the reference the tests compare runs with, table for "
        "table.",
        "- A nest visit's read is one compiled call too (`compiled.nest_read`, through the "
        "index `nest_read_grid`): the senders in range, the one read, the loss and the "
        "response, each drawn from the reader's nest stream where the Python draws it; "
        "Python then records the read and makes the commitment change, if any "
        "(`NestCommunication._compiled_visit_end`; `visit_end` in Python is the tests' "
        "reference).",
        "- In a swarm without an index, without collision avoidance or a trajectory log, "
        "a committed robot's nest arrival is one compiled call (`compiled.nest_arrival`, "
        "from `Foraging.decide`): its pose, its read, and, when the read changed nothing, "
        "its next chained loop plan, capped at its abandonment time and installed in the "
        "swarm's plan arrays. Python records the read and builds the plan's decisions; a "
        "read that recruits or inhibits, and an uncommitted robot, go on through the "
        "Python handlers. The tests compare runs made each way, table for table.",
        "- A snapshot's positions and census are one compiled call (`Swarm.census`), and "
        "the naming games' counts of a snapshot one compiled pass over the inventories "
        "(`compiled.naming_census`, tested against the numpy counts it replaced).",
        "- Collision avoidance takes its candidate pairs from the grid and solves them in "
        "one compiled loop (`compiled.first_approaches`; for a robot that re-plans, its "
        "reach test and its approaches in one call, `compiled.approaches_of`), piece by "
        "piece as the pairwise loop does (to the bit; the loop, `Avoidance.first_approach`, "
        "stays the reference).",
        "- Contacts (abm/contacts.py): a pair can touch within a window only if it is "
        "within `d_comm + v * window` at one of the window's ends, so the coarse pass "
        "grids the robots at the window instants with cells of that side, a few thousand "
        "positions at a time, and keeps each candidate window once; runs of candidate "
        "windows of a pair (spans) are cut at both robots' breakpoints and solved exactly, "
        "roots computed only on pieces whose relative motion passes within `d_comm`. The "
        "coarse tests and the exact solve are compiled loops (Numba, abm/compiled.py) that "
        "compute what their numpy references in abm/contacts.py compute, to the bit (the "
        "tests compare them), in one pass without temporaries instead of many numpy "
        "passes over every piece: a crowded nest cuts the spans into many short pieces. "
        "The coarse pass copies a frame's robots in cell order, so that its pair loop "
        "reads memory in sequence, and keeps a window by a conditional count rather than "
        "a jump; the spans are joined chunk by chunk of time and solved in the order they "
        "close, so that the exact solve reads the segments of one stretch of time together "
        "(the robots' tracks are far larger than the caches: in pair order it took half as "
        "long again); the contacts table's rows come in that order.",
        "- Every result is the one of the all-pairs engine: the golden baseline is "
        "unchanged and tests compare each query with brute force on random scenes.", ""]
    if not bench and not scale:
        lines += ["No benchmark results yet: run `make bench` and `make bench-scale`.", ""]
    return "\n".join(lines)


def write_report(bench: Path = BENCH, scale: Path = SCALE, doc: Path = DOC) -> Path:
    """Render the page (and its figure, beside it) from the JSON results that exist."""
    figure = doc.with_name("performance_scaling.png")
    scale_data = _load(scale)
    doc.write_text(render(_load(bench), scale_data, figure if scale_data else None))
    return doc


if __name__ == "__main__":
    print(write_report())
