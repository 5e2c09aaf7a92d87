"""The ``abm`` command line: run experiments, query the store, draw figures.

Exit codes: 0 success, 2 bad input (config, SQL, database in use), 130 interrupted.
"""

from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path
from typing import TYPE_CHECKING

import duckdb
import yaml

from abm.config import ConfigError, load_experiment, parse_override

if TYPE_CHECKING:
    import pandas as pd

RESULTS = Path("results")


class UsageError(Exception):
    """A user-facing error: one line, exit code 2."""


def _experiments(args):
    overrides = [parse_override(s) for s in args.set or []]
    return [load_experiment(path, overrides, seeds=args.seeds) for path in args.config]


# ---------------------------------------------------------------------------------------
def cmd_run(args) -> int:
    from abm.sweep import sweep

    experiments = _experiments(args)
    names = [e.name for e in experiments]
    if len(set(names)) < len(names):
        raise ConfigError(f"experiment names must differ, got {names}")
    if args.db:
        db = Path(args.db)
    elif len(experiments) == 1:
        db = RESULTS / f"{names[0]}.duckdb"
    else:
        db = RESULTS / f"{Path(args.config[0]).resolve().parent.name}.duckdb"
    if args.workers < 1:
        raise ConfigError(f"--workers: expected an integer >= 1, got {args.workers}")
    specs = [spec for e in experiments for spec in e.run_specs()]
    label = names[0] if len(names) == 1 else f"{len(names)} experiments"
    report = sweep(specs, db, workers=args.workers, dask=args.dask, progress=not args.quiet,
                   desc=label, replace=args.replace)
    if report.stale and report.replaced:
        print(f"replaced {report.stale} runs of these experiments made with other "
              "configurations or another version of the engine", file=sys.stderr)
    elif report.stale:
        print(f"warning: {db} holds {report.stale} runs of these experiments made with other "
              "configurations or another version of the engine; they are kept: rerun with "
              "--replace to delete them and simulate the current ones", file=sys.stderr)
    state = "interrupted" if report.interrupted else "done"
    print(
        f"{label}: {state}; {report.done} runs written, {report.skipped} already in the "
        f"database, {report.failed} failed, in {report.wall_s:.1f} s -> {db}"
    )
    if report.interrupted:
        print("rerun the same command to resume: finished runs are kept", file=sys.stderr)
        return 130
    return 0


def cmd_config(args) -> int:
    for exp in _experiments(args):
        _print_experiment(exp)
    return 0


def _print_experiment(exp) -> None:
    print(f"# experiment: {exp.name} ({len(exp.seeds)} seeds x {len(exp.conditions())} "
          f"conditions = {len(exp.run_specs())} runs)")
    if exp.grid:
        print(yaml.safe_dump({"grid": {k: list(v) for k, v in exp.grid.items()}},
                             sort_keys=False).rstrip())
    print(yaml.safe_dump(exp.base.to_dict(), sort_keys=False).rstrip())


def _sql_params(sql: str, pairs: list[str]) -> dict:
    params = {}
    for text in pairs or []:
        if "=" not in text:
            raise UsageError(f"-p {text}: expected name=value")
        name, raw = text.split("=", 1)
        params[name.strip()] = yaml.safe_load(raw)
    used = set(re.findall(r"\$([A-Za-z_]\w*)", sql))
    missing = used - set(params)
    if missing:
        raise UsageError(f"the query needs parameter(s) {', '.join(sorted(missing))}: "
                         "pass them with -p name=value")
    return {k: v for k, v in params.items() if k in used}


def cmd_query(args) -> int:
    from abm.store import Store, read_sql_file

    if (args.file is None) == (args.execute is None):
        raise UsageError("give exactly one of FILE.sql or -e SQL")
    sql = args.execute if args.execute is not None else read_sql_file(args.file)
    params = _sql_params(sql, args.param)
    with Store(args.db, read_only=True) as store:
        try:
            df = store.query(sql, params)
        except duckdb.Error as exc:
            raise UsageError(f"query failed: {str(exc).splitlines()[0]}") from None
    if args.csv:
        df.to_csv(sys.stdout, index=False)
    else:
        print(df.to_string(index=False, max_rows=args.max_rows) if len(df) else "(no rows)")
    return 0


def _pct(iv) -> str:
    """'42 [33-52]': a share in percent with its 95 % interval."""
    return f"{100 * iv.estimate:.0f} [{100 * iv.lo:.0f}-{100 * iv.hi:.0f}]"


def summary_table(store) -> pd.DataFrame:
    """sql/summary.sql, one line per condition, every share and median with its 95 %
    interval: shares Clopper-Pearson (class shares of the classified runs, weights as
    docs/model.md §7.5), the median convergence time Kaplan-Meier over every run with the
    unconverged ones censored at their end (how many: 'cens.')."""
    import numpy as np
    import pandas as pd

    from abm.store import read_sql_file
    from analysis import stats

    table = store.query(read_sql_file("summary.sql"))
    runs = store.query(
        "SELECT experiment, game, p_sigma, CASE WHEN game_kind = 'none' THEN NULL ELSE p_s "
        "END AS p_s, converged, t_conv, t_end FROM runs WHERE status = 'ok'")
    rows = []
    for r in table.itertuples(index=False):
        sel = runs[(runs.experiment == r.experiment) & (runs.game == r.game)
                   & np.isclose(runs.p_sigma, r.p_sigma)
                   & (runs.p_s.isna() if pd.isna(r.p_s) else np.isclose(runs.p_s, r.p_s))]
        n = int(r.runs)
        row = {"experiment": r.experiment, "game": r.game, "p_sigma": f"{r.p_sigma:g}",
               "p_s": "" if pd.isna(r.p_s) else f"{r.p_s:g}", "runs": n, "failed": int(r.failed),
               "P_O/P_X/P_U_end": "" if not n else f"{r.p_o_end:g}/{r.p_x_end:g}/{r.p_u_end:g}",
               "consensus_%": _pct(stats.share(r.consensus, n)) if n else "",
               "split_%": _pct(stats.share(r.split, n)) if n else ""}
        if pd.isna(r.p_s) or not n:
            row.update({"converged_%": "", "median_t_conv_s": "", "OO/OX/XO/XX_%": ""})
        else:
            done = sel.converged.fillna(False).astype(bool).to_numpy()
            km = stats.km_median(np.where(done, sel.t_conv, sel.t_end), done)
            m = km.median
            if np.isinf(m.estimate):
                median = f"> {sel.t_end.max():g} ({km.censored} cens.)"
            else:
                hi = "inf" if np.isinf(m.hi) else f"{m.hi:.0f}"
                median = f"{m.estimate:.0f} [{m.lo:.0f}-{hi}] ({km.censored} cens.)"
            k = float(r.classified)
            classes = ", ".join(f"{name} {_pct(stats.share(getattr(r, name.lower()) or 0, k))}"
                                for name in ("OO", "OX", "XO", "XX")) if k else ""
            row.update({"converged_%": _pct(stats.share(r.converged, n)),
                        "median_t_conv_s": median, "OO/OX/XO/XX_%": classes})
        row["wall_s_per_run"] = r.wall_s_per_run
        rows.append(row)
    return pd.DataFrame(rows)


def cmd_summary(args) -> int:
    from abm.store import Store

    if not args.neighbourhood:
        with Store(args.db, read_only=True) as store:
            table = summary_table(store)
        print(table.to_string(index=False) if len(table) else "(no rows)")
        return 0
    from analysis.figures.topology import neighbourhood_of, neighbourhood_summary

    with Store(args.db, read_only=True) as store:
        data = neighbourhood_of(store, args.t_from, args.t_to)
    if data.empty:
        print("(no locked-population run with contacts)")
        return 0
    print(f"neighbourhoods over {args.t_from:g} to {args.t_to:g} s (sql/neighbourhood.sql):")
    print(neighbourhood_summary(data).round(3).to_string(index=False))
    return 0


def cmd_figures(args) -> int:
    from abm.store import Store
    from analysis.figures import FIGURES, draw

    names = args.only.split(",") if args.only else list(FIGURES)
    unknown = [n for n in names if n not in FIGURES]
    if unknown:
        raise UsageError(f"--only: unknown figure {unknown[0]!r}; allowed: {', '.join(FIGURES)}")
    out = Path(args.out) if args.out else RESULTS / "figures"
    with Store(args.db, read_only=True) as store:
        for name in names:
            try:
                paths = draw(name, store, out)
            except ValueError as exc:  # the database lacks the runs the figure needs
                raise UsageError(str(exc)) from None
            for path in paths:
                print(path)
    return 0


def cmd_paper(args) -> int:
    from analysis.paper import run_paper

    out = Path(args.out) if args.out else RESULTS / ("paper-quick" if args.quick else "paper")
    report, path = run_paper(out, quick=args.quick, workers=args.workers, dask=args.dask,
                             progress=not args.quiet)
    if report.interrupted:
        print("interrupted: rerun the same command to resume", file=sys.stderr)
        return 130
    print(f"paper: {report.done} runs simulated, {report.skipped} already done, "
          f"{report.failed} failed -> {path}")
    return 0


def cmd_render(args) -> int:
    from abm.store import Store
    from analysis.render import RenderError, render

    with Store(args.db, read_only=True) as store:
        run_id = args.run
        if run_id is None:
            found = store.query("SELECT DISTINCT run_id FROM segments ORDER BY run_id LIMIT 1")
            if found.empty:
                raise UsageError(f"{args.db}: no run with recorded trajectories "
                                 "(record_trajectories: true)")
            run_id = found.run_id[0]
        try:
            path = render(store, run_id, Path(args.out), args.start, args.end, args.every,
                          args.fps, args.range)
        except RenderError as exc:
            raise UsageError(str(exc)) from None
    print(path)
    return 0


# ---------------------------------------------------------------------------------------
def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="abm", description=__doc__.splitlines()[0])
    sub = p.add_subparsers(dest="command", required=True)

    def experiment_args(q):
        q.add_argument("config", nargs="+", help="experiment YAML file(s) (see configs/)")
        q.add_argument("--set", action="append", metavar="KEY=VALUE",
                       help="override a key (a list value sweeps it); repeatable")
        q.add_argument("--seeds", help="seeds: N, A:B or a YAML list (overrides the file)")

    q = sub.add_parser("run", help="run experiments' runs into one DuckDB file")
    experiment_args(q)
    q.add_argument("--workers", type=int, default=1, help="worker processes (default 1)")
    q.add_argument("--db", help="database file (default results/EXPERIMENT.duckdb, or "
                   "results/FOLDER.duckdb for several files of one folder)")
    q.add_argument("--dask", metavar="local|tcp://HOST:PORT",
                   help="run on Dask: 'local' starts a LocalCluster, else a scheduler address")
    q.add_argument("--dask-scheduler", dest="dask", help="alias of --dask ADDRESS")
    q.add_argument("--quiet", action="store_true", help="no progress bar")
    q.add_argument("--replace", action="store_true",
                   help="delete runs of the same experiments made with other configurations "
                   "or another version of the engine, and simulate the current ones")
    q.set_defaults(fn=cmd_run)

    q = sub.add_parser("config", help="print an experiment's resolved configuration")
    experiment_args(q)
    q.set_defaults(fn=cmd_config)

    q = sub.add_parser("query", help="run SQL on a database and print the answer")
    q.add_argument("db")
    q.add_argument("file", nargs="?", help="a .sql file (path, or a name in sql/)")
    q.add_argument("-e", "--execute", metavar="SQL", help="SQL text instead of a file")
    q.add_argument("-p", "--param", action="append", metavar="NAME=VALUE",
                   help="a query parameter ($NAME in the SQL); repeatable")
    q.add_argument("--csv", action="store_true", help="CSV instead of a table")
    q.add_argument("--max-rows", type=int, default=None, help="truncate long tables")
    q.set_defaults(fn=cmd_query)

    q = sub.add_parser("summary", help="one line per condition of a database (sql/summary.sql)")
    q.add_argument("db")
    q.add_argument("-p", "--param", action="append", metavar="NAME=VALUE")
    q.add_argument("--neighbourhood", action="store_true",
                   help="instead: per locked condition, P(no other-population neighbour), "
                        "mean own-population neighbours, P(5 or more neighbours)")
    q.add_argument("--t-from", type=float, default=1000.0)
    q.add_argument("--t-to", type=float, default=4000.0)
    q.set_defaults(fn=cmd_summary)

    q = sub.add_parser("figures", help="draw the paper's figures from a database")
    q.add_argument("db")
    q.add_argument("--only", help="comma-separated figure names (default: all)")
    q.add_argument("--out", help="output folder (default results/figures)")
    q.set_defaults(fn=cmd_figures)

    q = sub.add_parser("paper", help="every experiment of the paper, every figure, REPORT.md")
    q.add_argument("--quick", action="store_true", help="10 seeds per condition")
    q.add_argument("--workers", type=int, default=2)
    q.add_argument("--out", help="output folder (default results/paper or results/paper-quick)")
    q.add_argument("--dask", metavar="local|tcp://HOST:PORT", help="run on Dask")
    q.add_argument("--quiet", action="store_true", help="no progress bar")
    q.set_defaults(fn=cmd_paper)

    q = sub.add_parser("render", help="animate one recorded run (GIF, or MP4 with ffmpeg)")
    q.add_argument("db")
    q.add_argument("--run", help="run id (default: the first run with trajectories)")
    q.add_argument("--out", default="results/run.gif", help="output .gif or .mp4")
    q.add_argument("--start", type=float, help="first frame time (default: end of warm-up)")
    q.add_argument("--end", type=float, help="last frame time (default: start + 1500 s)")
    q.add_argument("--every", type=float, default=5.0, help="simulated seconds per frame")
    q.add_argument("--fps", type=int, default=20, help="frames per second of the animation")
    q.add_argument("--range", action="store_true", help="draw each robot's communication range")
    q.set_defaults(fn=cmd_render)
    return p


def main(argv: list[str] | None = None) -> int:
    from abm.store import StoreBusyError, StoreError

    args = build_parser().parse_args(argv)
    try:
        return args.fn(args)
    except (ConfigError, UsageError, StoreBusyError, StoreError) as exc:
        print(f"abm: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("abm: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
