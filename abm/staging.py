"""Finished runs kept on disk until the sweep's writer commits them: ``DB.staged/``.

A sweep's driver puts each run it receives here first, as Arrow IPC files (one per
table, in a folder per run, renamed into place whole), so that a run is kept from the
moment it arrives whatever happens to the driver next. The writer then commits the staged
runs to DuckDB several at a time (``abm.sweep``): DuckDB logs a small insert to its
write-ahead log row by row and compresses it again at the checkpoint, so a commit of a
run or two costs about three times what the same rows cost in one large commit. Folders
are removed once their runs are committed; the next sweep on the database commits those
a killed sweep left. Writing a run here costs about 2 ms (the tables' buffers as they are).
"""

from __future__ import annotations

import contextlib
import os
import shutil
import sys
from collections.abc import Mapping
from pathlib import Path

import pyarrow as pa
import pyarrow.ipc as ipc

PART = ".part-"  # a folder still being written (never read; removed when found stale)


def staging_folder(db: Path) -> Path:
    """The folder beside ``db`` that holds its staged runs."""
    return db.with_name(db.name + ".staged")


class Staging:
    """The staged runs of one database."""

    def __init__(self, db: Path) -> None:
        self.root = staging_folder(Path(db))

    def put(self, tables: Mapping[str, pa.Table]) -> Path:
        """Keep one run's tables; returns its folder (named by the run id)."""
        run_id = str(tables["runs"].column("run_id")[0].as_py())
        self.root.mkdir(parents=True, exist_ok=True)
        part = self.root / f"{PART}{run_id}.{os.getpid()}"
        if part.exists():
            shutil.rmtree(part)
        part.mkdir()
        for name, table in tables.items():
            with pa.OSFile(str(part / f"{name}.arrow"), "wb") as sink, \
                    ipc.new_file(sink, table.schema) as writer:
                writer.write_table(table)
        final = self.root / run_id
        if final.exists():  # (staged before by a sweep that died before committing it)
            shutil.rmtree(final)
        os.rename(part, final)  # whole, or not there
        return final

    def left(self, clean: bool = False) -> list[Path]:
        """The runs staged and not committed, in name order; with ``clean`` (only the
        sweep that holds the database's lock), folders left half-written are removed."""
        if not self.root.is_dir():
            return []
        runs = []
        for path in sorted(self.root.iterdir()):
            if path.name.startswith(PART):
                if clean:
                    shutil.rmtree(path, ignore_errors=True)
            elif path.is_dir():
                runs.append(path)
        return runs

    def runs(self) -> list[pa.Table]:
        """The ``runs`` rows of the staged runs (what a read-only plan counts as stored)."""
        rows = []
        for path in self.left():
            try:
                rows.append(ipc.open_file(pa.memory_map(str(path / "runs.arrow"))).read_all())
            except (OSError, pa.ArrowInvalid):
                continue  # (dropped when the next sweep commits the others)
        return rows

    @staticmethod
    def rows(tables: Mapping[str, pa.Table]) -> int:
        """The rows of a run's largest table (what decides the cost of a commit)."""
        return max(table.num_rows for table in tables.values())

    def load(self, path: Path) -> dict[str, pa.Table] | None:
        """A staged run's tables (memory-mapped), or None if its folder cannot be read (a
        file cut short by a power loss: the run is then simply simulated again)."""
        tables = {}
        try:
            for file in sorted(path.glob("*.arrow")):  # (the map lives as long as the table)
                tables[file.stem] = ipc.open_file(pa.memory_map(str(file))).read_all()
        except (OSError, pa.ArrowInvalid) as exc:
            print(f"abm: warning: {path}: a staged run that cannot be read ({exc}); it is "
                  "dropped and will be simulated again", file=sys.stderr)
            shutil.rmtree(path, ignore_errors=True)
            return None
        if "runs" not in tables:
            shutil.rmtree(path, ignore_errors=True)
            return None
        return tables

    def drop(self, paths: list[Path]) -> None:
        """Remove committed runs (and the folder, once empty)."""
        for path in paths:
            shutil.rmtree(path, ignore_errors=True)
        with contextlib.suppress(OSError):  # (not empty, or gone)
            self.root.rmdir()
