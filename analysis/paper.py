"""``abm paper`` / ``make paper``: every experiment of docs/model.md §10, every figure, the report.

One resumable sweep over all the paper's experiments into one database, then every
figure of the registry (in a process of its own, while this one evaluates the claims),
then REPORT.md. ``quick`` keeps the first 10 seeds of each experiment (a subset of the
full sweep's runs: the same run ids).
"""

from __future__ import annotations

import fnmatch
import multiprocessing
import platform
import time
from concurrent.futures import ProcessPoolExecutor
from datetime import UTC, datetime
from pathlib import Path

from abm.config import Experiment, load_experiment, packaged_config, packaged_experiments
from abm.store import Store
from abm.sweep import SweepReport, sweep
from analysis.breakdown import time_breakdown
from analysis.claims import ClaimData
from analysis.figures import FIGURES, draw
from analysis.report import write_report, write_results

PAPER_CONFIGS = (  # packaged configs (configs/ in the repository)
    "paper/category/*.yaml",  # the longest runs first: fewer idle workers at the end
    "paper/naming/*.yaml",
    "paper/nss_end.yaml",
    "paper/neigh.yaml",
    "paper/neigh_exploring.yaml",
)
QUICK_SEEDS = 10


def paper_experiments(quick: bool = False, profile: str | None = None) -> list[Experiment]:
    """The experiments of docs/model.md §10 (with at most 10 seeds each when ``quick``),
    with a profile of configs/profiles/ applied over the defaults."""
    experiments = []
    packaged = sorted(p for paths in packaged_experiments().values() for p in paths)
    for pattern in PAPER_CONFIGS:
        for relative in (p for p in packaged if fnmatch.fnmatchcase(p, pattern)):
            exp = load_experiment(packaged_config(relative), profile=profile)
            if quick and len(exp.seeds) > QUICK_SEEDS:
                exp = Experiment(exp.name, exp.base, exp.grid, exp.seeds[:QUICK_SEEDS],
                                 exp.description)
            experiments.append(exp)
    return experiments


def other_profiles(out: Path, profile: str | None, quick: bool) -> dict[str, Path]:
    """The databases of the paper under the other profiles, beside ``out`` (results/paper,
    results/paper-NAME; -quick with ``quick``), that exist: profile name -> database."""
    from abm.config import PROFILE_DEFAULT, profile_names

    found = {}
    for name in profile_names():
        if name == (profile or PROFILE_DEFAULT):
            continue
        folder = "paper" + ("" if name == PROFILE_DEFAULT else f"-{name}") + (
            "-quick" if quick else "")
        db = out.parent / folder / "paper.duckdb"
        if db.exists():
            found[name] = db
    return found


def phase_line(phases: dict[str, float]) -> str:
    """One sentence: the wall-clock seconds of each step of ``abm paper`` (the sweep on
    its workers; the figures in a process of their own, beside the report's claims; the
    reports after it, in this process)."""
    parts = [f"{name} {seconds:.0f} s" for name, seconds in phases.items()]
    return (f"Wall clock of each step: {'; '.join(parts)} (the sweep on its workers; the "
            "figures drawn in a process of their own while REPORT.md's claims are "
            "evaluated, so those two overlap; the table above sums each run's own wall).")


def draw_figures(db: Path, figures: Path) -> tuple[list[Path], list[str], float]:
    """Every figure of the registry from database ``db`` (opened read-only) into
    ``figures``: the files drawn, a line for each figure not drawn (its runs are
    missing), and the wall seconds it took."""
    mark = time.perf_counter()
    drawn: list[Path] = []
    not_drawn = []
    with Store(db, read_only=True) as store:
        for name in FIGURES:
            try:
                drawn += draw(name, store, figures)
            except ValueError as exc:
                not_drawn.append(f"{name}: not drawn: {exc}")
    return drawn, not_drawn, time.perf_counter() - mark


def run_paper(out: Path, quick: bool = False, workers: int = 2, dask: str | None = None,
              progress: bool = True, dask_timeout: float = 10.0,
              results: Path | None = None,
              profile: str | None = None) -> tuple[SweepReport, Path]:
    """Run the paper's experiments (with ``profile`` applied) into ``out/paper.duckdb``,
    draw every figure into ``out/figures``, write ``out/REPORT.md`` (with the other
    profile's claims beside when its database exists) and, given ``results``, the measured
    results (``docs/results.md`` for ``make paper``)."""
    out.mkdir(parents=True, exist_ok=True)
    experiments = paper_experiments(quick, profile)
    specs = [spec for exp in experiments for spec in exp.run_specs()]
    db = out / "paper.duckdb"
    started = time.perf_counter()
    # replace: the report must describe this version of the engine, never an older one
    report = sweep(specs, db, workers=workers, dask=dask, progress=progress,
                   desc="paper (quick)" if quick else "paper", replace=True,
                   dask_timeout=dask_timeout)
    if report.interrupted:
        return report, db
    figures = out / "figures"
    phases = {"sweep": report.wall_s}  # wall seconds of each step, for the breakdown
    spawn = multiprocessing.get_context("spawn")  # (DuckDB is not fork-safe)
    with ProcessPoolExecutor(1, mp_context=spawn) as pool, \
            Store(db, read_only=True) as store:
        drawing = pool.submit(draw_figures, db, figures)  # beside the claims, below
        mark = time.perf_counter()
        data = ClaimData(store)  # (the claims, evaluated once for both pages)
        data.claims  # noqa: B018 (evaluated now, while the figures are drawn)
        claims_s = time.perf_counter() - mark
        drawn, not_drawn, phases["figures"] = drawing.result()
        for line in not_drawn:
            print(line)
        wall = time.perf_counter() - started
        header = (
            f"{'Quick look: the first 10 seeds of every condition' if quick else 'Full run'}; "
            f"{report.total} runs in {len(experiments)} experiment files "
            f"({report.done} simulated now, {report.skipped} already in the database, "
            f"{report.failed} failed); sweep, figures and report in {wall / 60:.1f} min "
            f"({report.wall_s / 60:.1f} min of sweep) on {workers} workers, "
            f"{platform.platform()}, {datetime.now(UTC):%Y-%m-%d %H:%M} UTC. "
            f"Database: `{db.name}`; rerunning resumes and skips finished runs. "
            f"Profile: `{profile or 'default'}` (configs/profiles/; `default` is the literal "
            "model)."
        )
        mark = time.perf_counter()
        path = write_report(store, out, figures, header,
                            others=other_profiles(out, profile, quick),
                            profile=profile or "default", data=data)
        phases["REPORT.md"] = claims_s + time.perf_counter() - mark
        if results is not None:
            mark = time.perf_counter()
            written = write_results(store, Path(results), profile=profile, data=data)
            phases[Path(results).name] = time.perf_counter() - mark
            print(f"measured results -> {written}")
        breakdown = time_breakdown(store) + "\n\n" + phase_line(phases)
    with path.open("a") as f:  # where the time goes, per experiment and per step
        f.write("\n\n## Where the time goes\n\n" + breakdown + "\n")
    print(breakdown)
    print(f"{len(drawn)} figure files in {figures}")
    return report, path
