"""``make bench-scale``: the cost of a run against N, beside a time-stepped numpy peer.

For each N (default 50, 200, 1000, 5000, 10000) on the scaled arena (``arena_scale:
density``, docs/model.md §1.1): one run of the spatial naming game at P_s = 0.001 without
stop at convergence, its tables written to a DuckDB file, in a fresh process each so that
its peak memory is its own: wall-clock and CPU seconds, peak resident memory, SimPy
events. The same N for ``abm.bench_stepped`` (the model stepped every 0.1 s with numpy
arrays over the whole swarm). Then the two long runs of the targets: 12000 s of 1000 and
of 10000 robots, and the engine on the similar arena (``arena_scale: similar``), where a
robot's work per second stays the paper's. Results go to
``docs/bench/bench_scale.json``; ``abm.perf_report`` turns them into
``docs/performance.md`` and its figure.
"""

from __future__ import annotations

import argparse
import json
import math
import platform
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

SIZES = (50, 200, 1000, 5000, 10000)


def scale_config(n: int, t_max: float, **extra):
    """The scaling study's configuration for ``n`` robots (``extra`` may set the arena)."""
    from abm.config import default_config

    values = {"n_robots": n, "arena_scale": "density", "game": "spatial", "p_s": 0.001,
              "stop_at_convergence": False, "t_max": t_max, **extra}
    return default_config().replace(**values)


def measure(kind: str, n: int, t_max: float, seed: int = 0, extra: str = "{}") -> dict:
    """One run in this process (called in a child): its cost and peak memory."""
    cfg = scale_config(n, t_max, **json.loads(extra))
    if kind == "engine":
        from abm.simulation import run
        from abm.store import Store

        # imports and compiled kernels' caches, not timed: 200 robots (above BRUTE_FORCE_N)
        # past warm-up load the neighbour index's kernels too
        run(scale_config(200, 300.0), 999)
    wall, cpu = time.perf_counter(), time.process_time()
    if kind == "engine":
        result = run(cfg, seed, experiment="bench_scale")
        sim_wall, sim_cpu = time.perf_counter() - wall, time.process_time() - cpu
        with tempfile.TemporaryDirectory() as tmp, Store(Path(tmp) / "s.duckdb") as store:
            store.write_run(result.tables)
        rows = {name: t.num_rows for name, t in result.tables.items()}
        counters = {"events": result.summary["n_events"], "rows": rows,
                    "converged": result.summary.get("converged"),
                    "t_conv": result.summary.get("t_conv")}
    else:
        from abm.bench_stepped import run_stepped

        counters = run_stepped(cfg, seed)
        sim_wall, sim_cpu = time.perf_counter() - wall, time.process_time() - cpu
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024  # kB on Linux
    return {"kind": kind, "n": n, "t_max": t_max, "seed": seed, "extra": json.loads(extra),
            "wall_s": time.perf_counter() - wall, "cpu_s": time.process_time() - cpu,
            "sim_wall_s": sim_wall, "sim_cpu_s": sim_cpu, "peak_rss_bytes": peak,
            "us_per_robot_s": 1e6 * sim_cpu / (n * t_max), **counters}


def in_child(kind: str, n: int, t_max: float, seed: int = 0, extra: dict | None = None) -> dict:
    """``measure`` in a fresh Python process (its own peak memory)."""
    code = ("import json, sys; from abm.bench_scale import measure; a = sys.argv; "
            "print(json.dumps(measure(a[1], int(a[2]), float(a[3]), int(a[4]), a[5])))")
    out = subprocess.run([sys.executable, "-c", code, kind, str(n), str(t_max), str(seed),
                          json.dumps(extra or {})], check=True, capture_output=True, text=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def fit_exponent(ns: list[float], values: list[float]) -> float:
    """Least-squares slope of log(value) against log(N)."""
    lx = [math.log(n) for n in ns]
    ly = [math.log(v) for v in values]
    mx, my = sum(lx) / len(lx), sum(ly) / len(ly)
    return sum((a - mx) * (b - my) for a, b in zip(lx, ly, strict=True)) / sum(
        (a - mx) ** 2 for a in lx)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="abm-bench-scale", description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", default=",".join(map(str, SIZES)))
    parser.add_argument("--t-max", type=float, default=2000.0,
                        help="simulated seconds of the scaling runs")
    parser.add_argument("--repeats", type=int, default=2, help="runs per N below 5000")
    parser.add_argument("--no-long", action="store_true", help="skip the 12000 s runs")
    parser.add_argument("--long-sizes", default="1000,10000",
                        help="N of the 12000 s runs")
    parser.add_argument("--no-scaling", action="store_true", help="only the 12000 s runs")
    parser.add_argument("--similar-sizes", default="50,200,1000",
                        help="N of the engine's runs on the similar arena ('' for none)")
    parser.add_argument("--merge", action="store_true",
                        help="keep the rows of --out that this invocation does not redo "
                             "(pieces of the study run apart, e.g. in parallel)")
    parser.add_argument("--no-stepped", action="store_true")
    parser.add_argument("--out", default="docs/bench/bench_scale.json")
    parser.add_argument("--doc", default="docs/performance.md")
    args = parser.parse_args(argv)
    sizes = [int(s) for s in args.sizes.split(",")]
    rows = []
    for n in [] if args.no_scaling else sizes:
        kinds = ["engine"] + ([] if args.no_stepped else ["stepped"])
        for kind in kinds:
            for rep in range(args.repeats if n < 5000 else 1):
                row = in_child(kind, n, args.t_max, seed=rep)
                row["study"] = "scaling"
                rows.append(row)
                print(f"{kind:<8} N={n:<6} {args.t_max:.0f} s: wall {row['sim_wall_s']:.2f} s, "
                      f"cpu {row['sim_cpu_s']:.2f} s ({row['us_per_robot_s']:.2f} us CPU per "
                      f"robot-second), peak {row['peak_rss_bytes'] / 2**20:.0f} MiB", flush=True)
    for n in [int(s) for s in args.similar_sizes.split(",") if s]:
        for rep in range(args.repeats):
            row = in_child("engine", n, args.t_max, seed=rep, extra={"arena_scale": "similar"})
            row["study"] = "similar"
            rows.append(row)
            print(f"similar  N={n:<6} {args.t_max:.0f} s: cpu {row['sim_cpu_s']:.2f} s "
                  f"({row['us_per_robot_s']:.2f} us CPU per robot-second)", flush=True)
    if not args.no_long:
        for n in [int(s) for s in args.long_sizes.split(",")]:
            row = in_child("engine", n, 12000.0)
            row["study"] = "long"
            rows.append(row)
            print(f"long     N={n:<6} 12000 s: wall {row['sim_wall_s']:.1f} s, cpu "
                  f"{row['sim_cpu_s']:.1f} s, peak {row['peak_rss_bytes'] / 2**30:.2f} GiB",
                  flush=True)
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    if args.merge and out.is_file():
        def key(r: dict) -> tuple:
            return r.get("study"), r["kind"], r["n"], r["seed"], r["t_max"]

        new = {key(r) for r in rows}
        rows = [r for r in json.loads(out.read_text())["results"] if key(r) not in new] + rows
    out.write_text(json.dumps({"machine": platform.platform(),
                               "python": platform.python_version(), "results": rows},
                              indent=1))
    print(f"-> {out}")
    from abm.perf_report import write_report

    print(f"-> {write_report(scale=out, doc=Path(args.doc))}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
