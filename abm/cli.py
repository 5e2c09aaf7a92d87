"""The ``abm`` command line: run experiments, query the store, draw figures.

Exit codes: 0 success, 2 bad input (config, SQL, database in use), 130 interrupted.
"""

from __future__ import annotations

import argparse
import contextlib
import math
import os
import re
import sys
from pathlib import Path
from typing import TYPE_CHECKING

import duckdb
import yaml

from abm.config import (
    NAME_RE,
    ConfigError,
    load_experiment,
    packaged_experiments,
    parse_override,
    parse_value,
    resolve_config,
)

if TYPE_CHECKING:
    import pandas as pd

RESULTS = Path("results")
MAX_WORKERS = 512


class UsageError(Exception):
    """A user-facing error: one line, exit code 2."""


def _experiments(args) -> list:
    overrides = [parse_override(s) for s in args.set or []]
    profile = getattr(args, "profile", None)
    return [load_experiment(path, overrides, seeds=args.seeds, profile=profile)
            for path in args.config]


def _check_workers(workers: int) -> None:
    if not 1 <= workers <= MAX_WORKERS:
        raise UsageError(f"--workers: expected an integer in [1, {MAX_WORKERS}], got {workers}")


def _finite(name: str, value: float | None, positive: bool = False) -> None:
    if value is None:
        return
    if not math.isfinite(value) or (positive and value <= 0):
        allowed = "a finite number > 0" if positive else "a finite number"
        raise UsageError(f"{name}: expected {allowed}, got {value:g}")


def _dask_args(args) -> None:
    """Check --dask and --dask-timeout (the address's form only: nothing connects here)."""
    from abm.sweep import ExecutorError, check_dask_address

    if args.dask is not None:
        try:
            check_dask_address(args.dask)
        except ExecutorError as exc:
            raise UsageError(str(exc)) from None
    if args.dask_timeout is None:
        raw = os.environ.get("ABM_DASK_TIMEOUT", "10")
        try:
            args.dask_timeout = float(raw)
        except ValueError:
            raise UsageError(f"ABM_DASK_TIMEOUT: expected seconds > 0, got {raw!r}") from None
    _finite("--dask-timeout", args.dask_timeout, positive=True)


def _database(args, experiments: list) -> Path:
    names = [e.name for e in experiments]
    if args.db is not None:
        db = Path(args.db)
    elif len(experiments) == 1:
        db = RESULTS / f"{names[0]}.duckdb"
    else:
        folder = Path(str(resolve_config(args.config[0]))).parent.name
        if not NAME_RE.fullmatch(folder):
            raise UsageError(f"--db: needed for several experiments (the folder name {folder!r} "
                             "is no database name)")
        db = RESULTS / f"{folder}.duckdb"
    if not str(args.db if args.db is not None else db).strip() or db.is_dir():
        raise UsageError(f"--db: expected a database file, got the folder {str(db)!r}")
    return db


def _stale_message(report, db: Path) -> str | None:
    parts = []
    if report.stale_config:
        parts.append(f"{report.stale_config} made with configurations that the current "
                     "files no longer produce")
    if report.stale_engine:
        parts.append(f"{report.stale_engine} made by another version of the engine")
    if not parts:
        return None
    what = " and ".join(parts)
    if report.replaced:
        return f"replaced {report.stale} runs of these experiments: {what}"
    return (f"warning: {db} holds {report.stale} runs of these experiments: {what}; they are "
            "kept: rerun with --replace to delete them and simulate the current ones")


# ---------------------------------------------------------------------------------------
def cmd_run(args) -> int:
    from abm.sweep import plan, sweep

    if args.live:
        return _run_live(args)
    for name, value in (("--speed", args.speed), ("--port", args.port)):
        if value is not None:
            raise UsageError(f"{name}: only with --live")
    _check_workers(args.workers)
    _dask_args(args)
    experiments = _experiments(args)
    names = [e.name for e in experiments]
    if len(set(names)) < len(names):
        raise ConfigError(f"experiment names must differ, got {names}")
    db = _database(args, experiments)
    specs = [spec for e in experiments for spec in e.run_specs()]
    label = names[0] if len(names) == 1 else f"{len(names)} experiments"
    if args.dry_run:
        look = plan(specs, db, replace=args.replace)
        simulated = sum(s.config.t_max for s in look.todo)
        kept = "" if not look.stale else (
            f", {len(look.stale)} stale runs " + ("to delete" if args.replace else "kept"))
        print(f"dry run: {len(look.todo)} runs to simulate, {len(look.specs) - len(look.todo)} "
              f"already in the database{kept} -> {db}")
        print(f"estimate: at most {simulated:.0f} simulated seconds ({len(look.todo)} runs up to "
              "their t_max; runs that stop at convergence take less); nothing was written")
        return 0
    report = sweep(specs, db, workers=args.workers, dask=args.dask, progress=not args.quiet,
                   desc=label, replace=args.replace, dask_timeout=args.dask_timeout)
    message = _stale_message(report, db)
    if message:
        print(message, file=sys.stderr)
    state = "interrupted" if report.interrupted else "done"
    if report.recovered:
        print(f"{label}: {report.recovered} runs staged by an earlier sweep that was killed "
              "committed first")
    staged = (f" ({report.staged} of them staged beside the database, committed by the "
              "next sweep on it)" if report.staged else "")
    print(
        f"{label}: {state}; {report.done} runs written{staged}, {report.skipped} already in "
        f"the database, {report.failed} failed, in {report.wall_s:.1f} s -> {db}"
    )
    if report.interrupted:
        print("rerun the same command to resume: finished runs are kept", file=sys.stderr)
        return 130
    return 0


def _run_live(args) -> int:
    """``abm run CONFIG --live``: the experiment's first run, simulated while its page
    shows it (analysis.serve.serve_live)."""
    from analysis.serve import ServeError, serve_live

    for given, name in ((args.dask, "--dask"), (args.dry_run, "--dry-run"),
                        (args.replace, "--replace"), (args.workers != 1, "--workers")):
        if given:
            raise UsageError(f"{name}: not with --live (one run, simulated in this process)")
    _finite("--speed", args.speed, positive=True)
    specs = [spec for e in _experiments(args) for spec in e.run_specs()]
    spec = specs[0]
    if len(specs) > 1:
        print(f"--live: {len(specs)} runs in {', '.join(args.config)}; watching the first "
              f"({spec.experiment}, seed {spec.seed}; --seeds and --set choose another)",
              file=sys.stderr)
    try:
        return serve_live(spec, speed=20.0 if args.speed is None else args.speed,
                          port=8765 if args.port is None else args.port, db=args.db)
    except ServeError as exc:
        raise UsageError(str(exc)) from None


def cmd_config(args) -> int:
    if args.list:
        for name, paths in sorted(packaged_experiments().items()):
            for path in paths:
                print(f"{name:24s} {path}" + ("  (ambiguous: give the path)"
                                              if len(paths) > 1 else ""))
        return 0
    if not args.config:
        raise UsageError("give at least one CONFIG (a file, or a packaged experiment name: "
                         "abm config --list lists them)")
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


_IDENT = re.compile(r"[A-Za-z_]\w*")
_DOLLAR_QUOTE = re.compile(r"\$([A-Za-z_]\w*)?\$")


def sql_parameter_names(sql: str) -> set[str]:
    """The ``$name`` parameters of a SQL text, skipping '...' strings, "..." identifiers,
    -- and /* */ comments and $$...$$ / $tag$...$tag$ strings."""
    names: set[str] = set()
    i, n = 0, len(sql)
    while i < n:
        c = sql[i]
        if c in "'\"":
            j = i + 1
            while True:
                j = sql.find(c, j)
                if j < 0:
                    j = n
                    break
                if sql.startswith(c * 2, j):  # a doubled quote is part of the text
                    j += 2
                    continue
                break
            i = j + 1
        elif sql.startswith("--", i):
            j = sql.find("\n", i)
            i = n if j < 0 else j + 1
        elif sql.startswith("/*", i):
            j = sql.find("*/", i + 2)
            i = n if j < 0 else j + 2
        elif c == "$" and not (i and (sql[i - 1].isalnum() or sql[i - 1] == "_")):
            quote = _DOLLAR_QUOTE.match(sql, i)
            name = _IDENT.match(sql, i + 1)
            if quote:
                j = sql.find(quote.group(0), quote.end())
                i = n if j < 0 else j + len(quote.group(0))
            elif name:
                names.add(name.group(0))
                i = name.end()
            else:
                i += 1
        elif c.isalnum() or c == "_":  # an identifier or number: a $ inside it is no parameter
            j = i
            while j < n and (sql[j].isalnum() or sql[j] in "_$"):
                j += 1
            i = j
        else:
            i += 1
    return names


def _sql_params(sql: str, pairs: list[str]) -> dict:
    params = {}
    for text in pairs or []:
        name, sep, raw = text.partition("=")
        name = name.strip()
        if not sep or not _IDENT.fullmatch(name):
            raise UsageError(f"-p {text}: expected NAME=VALUE, NAME a parameter ($NAME in the SQL)")
        if name in params:
            raise UsageError(f"-p {name}: given twice")
        params[name] = parse_value(raw, f"-p {name}")
    used = sql_parameter_names(sql)
    missing = used - set(params)
    if missing:
        raise UsageError(f"the query needs parameter(s) {', '.join(sorted(missing))}: "
                         "pass them with -p name=value")
    unused = set(params) - used
    if unused:
        have = ", ".join(f"${u}" for u in sorted(used)) or "none"
        raise UsageError(f"-p {sorted(unused)[0]}: the query has no such parameter "
                         f"(its parameters: {have})")
    return params


def cmd_query(args) -> int:
    from abm.store import Store, read_sql_file

    if (args.file is None) == (args.execute is None):
        raise UsageError("give exactly one of FILE.sql or -e SQL")
    if args.max_rows is not None and args.max_rows < 1:
        raise UsageError(f"--max-rows: expected an integer >= 1, got {args.max_rows}")
    sql = args.execute if args.execute is not None else read_sql_file(args.file)
    if not sql.strip():
        raise UsageError("-e: empty SQL: give a query" if args.execute is not None
                         else f"{args.file}: empty SQL file")
    params = _sql_params(sql, args.param)
    store = Store(args.db, read_only=True)
    try:
        df = store.query(sql, params)
    except (duckdb.Error, ValueError, TypeError, OverflowError) as exc:
        text = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise UsageError(f"query failed: {text}") from None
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
    _finite("--t-from", args.t_from)
    _finite("--t-to", args.t_to)
    if args.t_from >= args.t_to:
        raise UsageError(f"--t-from/--t-to: expected t_from < t_to, got {args.t_from:g} "
                         f"and {args.t_to:g}")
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
    if out.exists() and not out.is_dir():
        raise UsageError(f"--out: {out} is a file, expected a folder")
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

    _check_workers(args.workers)
    _dask_args(args)
    from abm.config import PROFILE_DEFAULT, load_profile

    load_profile(args.profile)  # an unknown name: one line, exit 2
    profile = None if args.profile in (None, PROFILE_DEFAULT) else args.profile
    folder = "paper" + (f"-{profile}" if profile else "") + ("-quick" if args.quick else "")
    out = Path(args.out) if args.out else RESULTS / folder
    if out.exists() and not out.is_dir():
        raise UsageError(f"--out: {out} is a file, expected a folder")
    results = Path(args.results) if args.results else None
    if results is not None and results.suffix != ".md":
        raise UsageError(f"--results: expected a .md file, got {results.name!r}")
    report, path = run_paper(out, quick=args.quick, workers=args.workers, dask=args.dask,
                             progress=not args.quiet, dask_timeout=args.dask_timeout,
                             results=results, profile=profile)
    if report.interrupted:
        print("interrupted: rerun the same command to resume", file=sys.stderr)
        return 130
    print(f"paper: {report.done} runs simulated, {report.skipped} already done, "
          f"{report.failed} failed -> {path}")
    return 0


def cmd_explore(args) -> int:
    from analysis.explore import load_study, study_plan

    _check_workers(args.workers)
    _dask_args(args)
    studies = [load_study(path) for path in args.spec]
    names = [s.name for s in studies]
    if len(set(names)) < len(names):
        raise ConfigError(f"study names must differ, got {names}")
    db = Path(args.db) if args.db else RESULTS / "explore" / f"{'+'.join(names)}.duckdb"
    if db.is_dir():
        raise UsageError(f"--db: expected a database file, got the folder {str(db)!r}")
    out = Path(args.out) if args.out else db.parent / db.stem
    if out.exists() and not out.is_dir():
        raise UsageError(f"--out: {out} is a file, expected a folder")
    if args.dry_run:
        from abm.sweep import plan

        for study in studies:
            pts, _, specs = study_plan(study)
            look = plan(specs, db)
            print(f"{study.name}: {study.design} design, {len(pts)} points x "
                  f"{len(study.bases)} bases: {len(look.specs)} distinct runs, "
                  f"{len(look.todo)} to simulate -> {db}")
        return 0
    from analysis.explore import run_study

    for study in studies if not args.analysis_only else ():
        report = run_study(study, db, workers=args.workers, dask=args.dask,
                           progress=not args.quiet, dask_timeout=args.dask_timeout)
        print(f"explore {study.name}: {report.done} runs simulated, {report.skipped} already "
              f"in the database, {report.failed} failed, in {report.wall_s:.1f} s -> {db}")
        if report.interrupted:
            print("interrupted: rerun the same command to resume", file=sys.stderr)
            return 130
    if args.analysis_only and not db.exists():
        raise UsageError(f"--analysis-only: {db}: no such database")
    if not args.no_analysis:
        from analysis.explore import analyse_studies

        for path in analyse_studies(db, studies, out, progress=not args.quiet):
            print(path)
    return 0


def cmd_render(args) -> int:
    from abm.store import Store
    from analysis.render import RenderError, check_frames, render

    try:
        check_frames(args.start, args.end, args.every, args.fps)
    except RenderError as exc:
        raise UsageError(str(exc)) from None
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


# ------------------------------------------------------------- abm view, abm serve
def cmd_view(args) -> int:
    from abm.store import Store
    from analysis.view import ViewError, write_view

    with Store(args.db, read_only=True) as store:
        try:
            path = write_view(store.con, args.run, args.out, contacts=not args.no_contacts)
        except ViewError as exc:
            raise UsageError(str(exc)) from None
    print(path)
    return 0


def cmd_serve(args) -> int:
    from analysis.serve import ServeError, serve

    try:
        return serve(args.db, host=args.host, port=args.port)
    except ServeError as exc:
        raise UsageError(str(exc)) from None


def _view_commands(sub) -> None:
    q = sub.add_parser("view", help="one self-contained HTML page that replays a recorded run")
    q.add_argument("db")
    q.add_argument("--run", help="run id (default: the first run with trajectories)")
    q.add_argument("--out", default="results/run.html", help="output .html file")
    q.add_argument("--no-contacts", action="store_true",
                   help="leave the contacts table out of the page (smaller file)")
    q.set_defaults(fn=cmd_view)

    q = sub.add_parser("serve", help="a local web page of a database's runs, with their views")
    q.add_argument("db")
    q.add_argument("--port", type=int, default=8765, help="TCP port (default 8765; 0: any free)")
    q.add_argument("--host", default="127.0.0.1",
                   help="address to bind (default 127.0.0.1, this machine only)")
    q.set_defaults(fn=cmd_serve)


# ---------------------------------------------------------------------------------------
class _Parser(argparse.ArgumentParser):
    """argparse, except that a usage error is one line (and exit code 2)."""

    def error(self, message: str):
        print(f"abm: error: {self.prog}: {one_line(message)} (see {self.prog} --help)",
              file=sys.stderr)
        sys.exit(2)


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(prog="abm", description=__doc__.splitlines()[0])
    sub = p.add_subparsers(dest="command", required=True)

    def experiment_args(q, nargs="+"):
        q.add_argument("config", nargs=nargs, help="experiment YAML file(s), or the names of "
                       "packaged experiments (abm config --list)")
        q.add_argument("--set", action="append", metavar="KEY=VALUE",
                       help="override a key (a list value sweeps it); repeatable")
        q.add_argument("--seeds", help="seeds: N, A:B or a JSON list (overrides the file)")
        profile_arg(q)

    def profile_arg(q):
        q.add_argument("--profile", metavar="NAME",
                       help="a profile of configs/profiles/ applied over the defaults, before "
                       "the experiment file's keys (default: the literal defaults)")

    def dask_args(q):
        q.add_argument("--dask", metavar="local|tcp://HOST:PORT|tls://HOST:PORT",
                       help="run on Dask: 'local' starts a LocalCluster, else a scheduler "
                       "address (tls:// uses the certificates of Dask's distributed.comm.tls "
                       "configuration)")
        q.add_argument("--dask-scheduler", dest="dask", help="alias of --dask ADDRESS")
        q.add_argument("--dask-timeout", type=float, metavar="S",
                       help="seconds to wait for the scheduler (default 10, or ABM_DASK_TIMEOUT)")

    q = sub.add_parser("run", help="run experiments' runs into one DuckDB file")
    experiment_args(q)
    q.add_argument("--workers", type=int, default=1, help="worker processes (default 1)")
    q.add_argument("--db", help="database file (default results/EXPERIMENT.duckdb, or "
                   "results/FOLDER.duckdb for several files of one folder)")
    dask_args(q)
    q.add_argument("--quiet", action="store_true", help="no progress bar")
    q.add_argument("--replace", action="store_true",
                   help="delete runs of the same experiments made with configurations the "
                   "current files no longer produce or by another version of the engine, "
                   "and simulate the current ones")
    q.add_argument("--dry-run", action="store_true",
                   help="validate everything and print what would be simulated; write nothing")
    q.add_argument("--live", action="store_true",
                   help="watch the first run while it is simulated: a local page (printed "
                   "address, 127.0.0.1) that pauses and paces the simulation; with --db, "
                   "the run is written there at its end (default: nothing written)")
    q.add_argument("--speed", type=float, metavar="X",
                   help="--live: simulated seconds per wall-clock second (default 20)")
    q.add_argument("--port", type=int, metavar="P",
                   help="--live: TCP port of the page (default 8765; 0: any free)")
    q.set_defaults(fn=cmd_run)

    q = sub.add_parser("config", help="print an experiment's resolved configuration")
    experiment_args(q, nargs="*")
    q.add_argument("--list", action="store_true", help="list the packaged experiments")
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
    q.add_argument("--out", help="output folder (default results/paper or results/paper-quick; "
                   "with --profile NAME: results/paper-NAME)")
    profile_arg(q)
    dask_args(q)
    q.add_argument("--quiet", action="store_true", help="no progress bar")
    q.add_argument("--results", metavar="FILE.md",
                   help="also write the measured results there (make paper: docs/results.md)")
    q.set_defaults(fn=cmd_paper)

    q = sub.add_parser("explore", help="a sensitivity study over config keys (a spec of "
                       "configs/explore/): runs, observables, claims per point, sensitivity")
    q.add_argument("spec", nargs="+", help="study spec YAML file(s) (e.g. "
                   "configs/explore/naming.yaml)")
    q.add_argument("--workers", type=int, default=2, help="worker processes (default 2)")
    q.add_argument("--db", help="database file (default results/explore/STUDY.duckdb)")
    q.add_argument("--out", help="folder of the tables, figures and summary (default: beside "
                   "the database, named after it)")
    q.add_argument("--no-analysis", action="store_true",
                   help="only simulate (the analysis can follow with the same command)")
    q.add_argument("--analysis-only", action="store_true",
                   help="simulate nothing: analyse the runs the database already holds")
    q.add_argument("--dry-run", action="store_true", help="print the plan, write nothing")
    q.add_argument("--quiet", action="store_true", help="no progress bar")
    dask_args(q)
    q.set_defaults(fn=cmd_explore)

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
    _view_commands(sub)
    return p


def one_line(text: str) -> str:
    """The message on one line: control characters (from a key or value the user gave)
    are shown escaped."""
    return "".join(c if c.isprintable() else repr(c)[1:-1] for c in text)


def main(argv: list[str] | None = None) -> int:
    from abm.store import StoreBusyError, StoreError
    from abm.sweep import ExecutorError

    try:
        args = build_parser().parse_args(argv)
    except SystemExit as exc:  # --help (0) or a usage error (2, one line)
        return exc.code if isinstance(exc.code, int) else 2
    try:
        return args.fn(args)
    except (ConfigError, UsageError, StoreBusyError, StoreError, ExecutorError) as exc:
        print(f"abm: error: {one_line(str(exc))}", file=sys.stderr)
        return 2
    except (KeyboardInterrupt, duckdb.InterruptException):
        print("abm: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # the reader went away (`abm config ... | head`): stop quietly
        with contextlib.suppress(OSError):
            os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0


if __name__ == "__main__":
    sys.exit(main())
