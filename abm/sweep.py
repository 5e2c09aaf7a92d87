"""Sweeps: run specs -> worker processes -> one writer -> DuckDB.

A spec's run id is a hash of (experiment, resolved config, seed), so a rerun skips what
the database already holds and resumes what is missing. Workers (a local process pool
with the ``spawn`` start method, or Dask distributed) return columnar records; only this
driver writes to DuckDB, one transaction per run. A run that raises is recorded as
failed, with its error, and does not stop the sweep.
"""

from __future__ import annotations

import concurrent.futures as cf
import multiprocessing
import sys
import time
import traceback
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass
from pathlib import Path

import pyarrow as pa

from abm import CODE_VERSION
from abm.config import RunSpec
from abm.records import runs_table
from abm.simulation import run


def simulate(spec: RunSpec) -> dict[str, pa.Table]:
    """Worker entry point: the run's tables; never raises (failures become a runs row)."""
    try:
        return run(spec.config, spec.seed, spec.experiment, spec.swept).tables
    except Exception as exc:  # recorded, not raised: one bad run must not stop a sweep
        return {"runs": runs_table([failed_row(spec, exc)])}


def failed_row(spec: RunSpec, exc: BaseException) -> dict:
    tb = traceback.extract_tb(exc.__traceback__)
    where = f" at {Path(tb[-1].filename).name}:{tb[-1].lineno}" if tb else ""
    return {
        "run_id": spec.run_id,
        "experiment": spec.experiment,
        "seed": spec.seed,
        "status": "failed",
        "error": f"{type(exc).__name__}: {exc}{where}",
        "code_version": CODE_VERSION,
        "swept": ",".join(spec.swept),
        "config": spec.config.to_dict(),
    }


# ---------------------------------------------------------------------------------------
# executors: one call, results in completion order, for every backend
# ---------------------------------------------------------------------------------------
class InlineExecutor:
    """Runs each spec in this process, one after the other (``--workers 1``)."""

    def map_unordered(self, fn: Callable, items: list) -> Iterator:
        return (fn(item) for item in items)

    def close(self) -> None:
        pass


class PoolExecutor:
    """A local process pool; workers are spawned (DuckDB is not fork-safe)."""

    def __init__(self, workers: int) -> None:
        self.pool = cf.ProcessPoolExecutor(
            max_workers=workers, mp_context=multiprocessing.get_context("spawn")
        )

    def map_unordered(self, fn: Callable, items: list) -> Iterator:
        futures = [self.pool.submit(fn, item) for item in items]
        return (f.result() for f in cf.as_completed(futures))

    def close(self) -> None:
        self.pool.shutdown(wait=False, cancel_futures=True)


class DaskExecutor:
    """Dask distributed: a scheduler address, or ``local`` for a LocalCluster."""

    def __init__(self, address: str, workers: int) -> None:
        from dask.distributed import Client, LocalCluster

        self.cluster = None
        if address == "local":
            self.cluster = LocalCluster(
                n_workers=workers, threads_per_worker=1, processes=True,
                dashboard_address=None, silence_logs=40,
            )
            self.client = Client(self.cluster)
        else:
            self.client = Client(address)

    def map_unordered(self, fn: Callable, items: list) -> Iterator:
        from dask.distributed import as_completed

        futures = [self.client.submit(fn, item, pure=False) for item in items]
        return (f.result() for f in as_completed(futures))

    def close(self) -> None:
        self.client.close()
        if self.cluster is not None:
            self.cluster.close()


def make_executor(workers: int = 1, dask: str | None = None):
    if dask:
        return DaskExecutor(dask, max(workers, 1))
    if workers <= 1:
        return InlineExecutor()
    return PoolExecutor(workers)


# ---------------------------------------------------------------------------------------
# the sweep
# ---------------------------------------------------------------------------------------
@dataclass
class SweepReport:
    db: Path
    total: int
    skipped: int
    done: int = 0
    failed: int = 0
    wall_s: float = 0.0
    interrupted: bool = False
    stale: int = 0
    replaced: bool = False


def sweep(specs: Iterable[RunSpec], db: str | Path, workers: int = 1, dask: str | None = None,
          progress: bool = True, desc: str = "runs", replace: bool = False) -> SweepReport:
    """Run every spec not yet finished in ``db``; write each result as it arrives.

    Runs of the same experiments that the current configurations no longer produce (the
    config file changed), or that another version of the engine made, are kept and counted
    as ``stale`` (a finished run is never simulated twice), or deleted and simulated anew
    with ``replace``.
    """
    from tqdm import tqdm  # the driver's imports: workers never load DuckDB or pandas

    from abm.store import Store

    specs = list(specs)
    started = time.perf_counter()
    with Store(db) as store:
        stale = store.stale_run_ids({s.experiment for s in specs}, {s.run_id for s in specs},
                                    CODE_VERSION)
        if stale and replace:
            store.delete_runs(stale)
        finished = store.finished_run_ids()
        todo = [s for s in specs if s.run_id not in finished]
        report = SweepReport(Path(db), len(specs), len(specs) - len(todo), stale=len(stale),
                             replaced=replace and bool(stale))
        if not todo:
            return report
        executor = make_executor(workers, dask)
        bar = tqdm(total=len(todo), desc=desc, unit="run", disable=not progress,
                   file=sys.stderr, dynamic_ncols=True)
        try:
            for tables in executor.map_unordered(simulate, todo):
                store.write_run(tables)
                if tables["runs"].column("status")[0].as_py() == "ok":
                    report.done += 1
                else:
                    report.failed += 1
                bar.set_postfix(failed=report.failed, refresh=False)
                bar.update(1)
        except KeyboardInterrupt:
            report.interrupted = True
        finally:
            bar.close()
            executor.close()
        report.wall_s = time.perf_counter() - started
        return report
