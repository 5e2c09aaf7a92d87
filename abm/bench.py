"""``make bench``: wall-clock figures of the engine on this machine.

Reports, for 12000 s runs of 50 robots (foraging only, the spatial naming game, the
per-step scheme, trajectories recorded): wall-clock seconds, SimPy events per second,
and SimPy's own floor (a bare timeout loop with the same number of events and processes,
measured in the same session), so the engine's overhead over SimPy is visible; the cost
of options (contacts recorded, collision avoidance, five sources) as CPU ratios paired by
seed, with intervals; then one paper condition of 100 runs on 2 workers, and the speed-up
of 2 workers over 1.
"""

from __future__ import annotations

import argparse
import json
import platform
import statistics
import tempfile
import time
from pathlib import Path

import simpy

from abm.config import build_experiment, default_config
from abm.simulation import run


def simpy_floor(n_events: int, n_processes: int = 50) -> float:
    """Seconds SimPy alone needs for ``n_events`` timeouts spread over ``n_processes``."""
    env = simpy.Environment()
    per = max(n_events // n_processes, 1)

    def loop(env, delay):
        for _ in range(per):
            yield env.timeout(delay)

    for i in range(n_processes):
        env.process(loop(env, 1.0 + i * 1e-3))
    start = time.perf_counter()
    env.run()
    return time.perf_counter() - start


def _warm(config) -> None:
    """A short run of ``config`` first: imports and caches, not timed."""
    run(config.replace(t_max=max(config.t_warmup, 300.0)), 1000)


def _measure(config, seed: int) -> tuple[float, float, int, float]:
    """One run: its wall and CPU seconds, SimPy events and simulated end."""
    start, cpu = time.perf_counter(), time.process_time()
    result = run(config, seed)
    return (time.perf_counter() - start, time.process_time() - cpu,
            result.summary["n_events"], result.summary["t_end"])


def bench_row(label: str, samples: list[tuple[float, float, int, float]]) -> dict:
    """Wall-clock statistics of single runs (median, min, max over the ``_measure``
    samples), beside SimPy's floor for as many events."""
    walls, cpus, events, t_ends = (list(column) for column in zip(*samples, strict=True))
    mean_events = statistics.mean(events)
    floor = statistics.median(simpy_floor(int(mean_events)) for _ in range(3))
    wall = statistics.median(walls)
    return {
        "benchmark": label,
        "runs": len(walls),
        "simulated_s": statistics.mean(t_ends),
        "wall_s_median": wall,
        "wall_s_mean": statistics.mean(walls),
        "wall_s_min": min(walls),
        "wall_s_max": max(walls),
        "cpu_s_median": statistics.median(cpus),
        "cpu_s_min": min(cpus),
        "cpu_s_max": max(cpus),
        "events_per_run": mean_events,
        "events_per_s": mean_events / wall,
        "simpy_floor_s": floor,
        "overhead_vs_simpy": wall / floor,
    }


def bench_run(label: str, config, seeds: range) -> dict:
    """``bench_row`` of runs of ``config`` over ``seeds``."""
    _warm(config)
    return bench_row(label, [_measure(config, seed) for seed in seeds])


def paired_ratio(label: str, num, den, seeds: range, target: float | None = None
                 ) -> tuple[dict, list, list]:
    """CPU seconds of runs with an option (``num``) over the same runs without (``den``),
    seed by seed: each seed's two runs are measured one after the other, in alternating
    order, so that a drift of the machine's speed (other work on the cores) cancels out of
    each seed's ratio. The median ratio with its distribution-free 95 % interval (order
    statistics), and the ratio of the runs' SimPy events (above 1 the option adds work);
    with the ``_measure`` samples of both sides (for their own ``bench_row``)."""
    from analysis import stats

    _warm(num)
    _warm(den)
    with_option, without = [], []
    for i, seed in enumerate(seeds):
        if i % 2 == 0:
            with_option.append(_measure(num, seed))
            without.append(_measure(den, seed))
        else:
            without.append(_measure(den, seed))
            with_option.append(_measure(num, seed))
    ratios = [a[1] / b[1] for a, b in zip(with_option, without, strict=True)]
    events = [a[2] / b[2] for a, b in zip(with_option, without, strict=True)]
    iv = stats.median(ratios)
    row = {"benchmark": label, "ratio": iv.estimate, "ratio_lo": iv.lo, "ratio_hi": iv.hi,
           "runs": len(ratios), "target": target, "events_ratio": statistics.median(events)}
    return row, with_option, without


def bench_messages(config, seeds: range) -> dict:
    """The cost of the ``messages`` table: CPU seconds of runs simulated and written to
    DuckDB with every nest read logged, against the same runs (same seeds) whose sink drops
    the reads (the nest still builds each read; only its logging, table and write go)."""
    from contextlib import nullcontext
    from unittest import mock

    from abm.records import RunRecords
    from abm.store import Store

    def cpu_and_rows(drop: bool) -> tuple[float, int]:
        total, rows = 0.0, 0
        sink = (mock.patch.object(RunRecords, "message", lambda self, read: None) if drop
                else nullcontext())
        with tempfile.TemporaryDirectory() as tmp, Store(Path(tmp) / "m.duckdb") as store, sink:
            run(config.replace(t_max=max(config.t_warmup, 300.0)), 1000)  # warm up
            for seed in seeds:
                cpu = time.process_time()
                result = run(config, seed)
                store.write_run(result.tables)
                total += time.process_time() - cpu
                rows += result.tables["messages"].num_rows
        return total / len(seeds), rows // len(seeds)

    dropped, _ = cpu_and_rows(True)
    logged, rows = cpu_and_rows(False)
    return {"benchmark": "messages table: runs written to DuckDB with every read logged, "
                         "over the same runs without (same seeds, CPU)",
            "ratio": logged / dropped, "messages_per_run": rows,
            "cpu_s_logged": logged, "cpu_s_dropped": dropped}


def bench_condition(runs: int = 100, workers: int = 2) -> dict:
    """One condition of the paper, stop at convergence, written to DuckDB."""
    from abm.sweep import sweep

    exp = build_experiment({"experiment": "bench_condition", "game": "spatial",
                            "p_sigma": 0.1, "p_s": 0.001}, "bench_condition", seeds=runs)
    with tempfile.TemporaryDirectory() as tmp:
        start = time.perf_counter()
        report = sweep(exp.run_specs(), Path(tmp) / "c.duckdb", workers=workers,
                       progress=False)
        wall = time.perf_counter() - start
    return {"benchmark": f"{runs} runs, spatial game, weak, P_s 0.001, stop at convergence, "
                         f"{workers} workers, records written",
            "runs": report.done, "wall_s": wall}


def bench_scaling(runs: int = 30, repeats: int = 2) -> dict:
    """The same sweep on 1 and on 2 workers (best of ``repeats``; spawn start-up included)."""
    from abm.sweep import sweep

    exp = build_experiment({"experiment": "bench", "grid": {"p_sigma": [0.7, 0.1]}}, "bench",
                           seeds=runs // 2)
    specs = exp.run_specs()
    walls = {1: float("inf"), 2: float("inf")}
    for _ in range(repeats):
        for workers in (1, 2):
            with tempfile.TemporaryDirectory() as tmp:
                start = time.perf_counter()
                sweep(specs, Path(tmp) / "b.duckdb", workers=workers, progress=False)
                walls[workers] = min(walls[workers], time.perf_counter() - start)
    return {
        "benchmark": f"sweep of {runs} foraging runs, records included",
        "wall_s_1_worker": walls[1],
        "wall_s_2_workers": walls[2],
        "speedup": walls[1] / walls[2],
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="abm-bench", description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=10, help="runs per benchmark")
    parser.add_argument("--out", default="docs/bench/bench.json")
    parser.add_argument("--no-scaling", action="store_true")
    args = parser.parse_args(argv)
    cfg = default_config()
    big = cfg.replace(n_robots=1000, arena_scale="density", game="spatial", p_s=0.001,
                      stop_at_convergence=False, t_max=2000.0)
    five = [[-2.5, 0.0, 0.3], [2.5, 0.0, 0.3], [0.0, 2.5, 0.3], [0.0, -2.5, 0.3],
            [1.77, 1.77, 0.3]]  # the paper's two, three more at the same distance
    short = cfg.replace(t_max=2000.0)
    # the cost of options: CPU ratios paired by seed (the machine's load moves every clock),
    # their runs also the option's rows (and the reference's) of the table
    contacts, contacts_on, strong = paired_ratio(
        "contact recording overhead (same seeds)", cfg.replace(record_contacts=True), cfg,
        range(args.runs))
    big_contacts, big_on, big_off = paired_ratio(
        "contact recording overhead at N = 1000 (same seeds)",
        big.replace(record_contacts=True), big, range(16), 2.0)
    avoidance, avoiding, not_avoiding = paired_ratio(
        "collision avoidance overhead, N = 50 (same seeds)", short.replace(avoidance=True),
        short, range(6), 3.0)
    sources, five_on, _ = paired_ratio("K = 5 sources over the paper's 2 (same seeds)",
                                       cfg.replace(sources=five), cfg, range(6 * args.runs),
                                       1.5)
    # what a category run of the paper costs without speaking and the game: its foraging,
    # nest reads and snapshots (the runs silent, P_s 0, to the same end)
    category = cfg.replace(game="category", r0=0.2, p_s=0.002, p_sigma=0.0, t_max=40000.0,
                           stop_at_convergence=False)
    silent, _, _ = paired_ratio(
        "category game, r0 0.2, P_s 0.002, 40000 s: CPU with speaking off (P_s 0) over the "
        "same runs (same seeds)", category.replace(p_s=0.0), category, range(8))
    rows = [bench_row("foraging, 50 robots, 12000 s (strong)", strong)]
    rows.append(bench_run("foraging, 50 robots, 12000 s (weak)", cfg.replace(p_sigma=0.1),
                          range(args.runs)))
    rows.append(bench_run("spatial game, P_s 0.002, no stop at convergence",
                          cfg.replace(game="spatial", p_s=0.002, stop_at_convergence=False),
                          range(max(3, args.runs // 2))))
    rows.append(bench_run("foraging, per_step interaction", cfg.replace(interaction="per_step"),
                          range(max(2, args.runs // 3))))
    rows.append(bench_run("foraging, trajectories recorded",
                          cfg.replace(record_trajectories=True), range(max(2, args.runs // 3))))
    rows.append(bench_row("foraging, contacts recorded", contacts_on))
    rows.append(bench_run("category game, r0 0.2, P_s 0.001, 40000 s",
                          cfg.replace(game="category", r0=0.2, p_s=0.001, p_sigma=0.0,
                                      t_max=40000.0, stop_at_convergence=False),
                          range(3)))
    plain, avoided = (bench_row("foraging, 2000 s", not_avoiding),
                      bench_row("foraging, collision avoidance, 2000 s", avoiding))
    rows += [plain, avoided]
    rows.append(bench_row("spatial game, N = 1000 scaled, P_s 0.001, 2000 s", big_off))
    rows.append(bench_row("same, contacts recorded", big_on))
    rows.append(bench_row("foraging, K = 5 sources, 12000 s", five_on))
    for row in rows:
        print(f"{row['benchmark']:<48} wall {row['wall_s_median']:.3f} s median "
              f"(min {row['wall_s_min']:.3f}, max {row['wall_s_max']:.3f}), "
              f"CPU {row['cpu_s_median']:.3f} s | "
              f"{row['events_per_run']:.0f} events, {row['events_per_s'] / 1e3:.0f} k events/s | "
              f"SimPy floor {row['simpy_floor_s']:.3f} s, overhead x{row['overhead_vs_simpy']:.1f}")
    # SimPy alone (a bare timeout loop) for the avoidance runs' events, over the run without
    avoidance["simpy_floor_ratio"] = avoided["simpy_floor_s"] / plain["cpu_s_median"]
    for row in (contacts, big_contacts, avoidance, sources, silent):
        rows.append(row)
        print(f"{row['benchmark']:<48} x{row['ratio']:.2f} [{row['ratio_lo']:.2f}, "
              f"{row['ratio_hi']:.2f}] the run without (CPU, paired over {row['runs']} seeds)")
    messages = bench_messages(cfg, range(args.runs))
    rows.append(messages)
    print(f"{messages['benchmark']}: x{messages['ratio']:.3f} "
          f"({messages['messages_per_run']} reads a run)")
    if not args.no_scaling:
        condition = bench_condition()
        rows.append(condition)
        print(f"{condition['benchmark']}: {condition['wall_s']:.1f} s")
        scaling = bench_scaling()
        rows.append(scaling)
        print(f"{scaling['benchmark']:<48} 1 worker {scaling['wall_s_1_worker']:.1f} s, "
              f"2 workers {scaling['wall_s_2_workers']:.1f} s, speed-up "
              f"x{scaling['speedup']:.2f}")
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps({"machine": platform.platform(), "python": platform.python_version(),
                               "results": rows}, indent=2))
    print(f"-> {out}")
    from abm.perf_report import write_report

    print(f"-> {write_report(bench=out)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
