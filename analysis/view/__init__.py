"""Watch a recorded run in a browser: ``abm view DB [--run RUN_ID] [--out run.html]``.

One self-contained HTML file (all JavaScript, CSS and data inline; no network, no
server) replays a run from its motion segments at the display's frame rate: the arena to
scale, the robots coloured by commitment with their words (or categories), the games as
short-lived lines, contacts and communication ranges on demand, live counters and the
snapshots' time series, with any number of sources (drawn where they are at each
instant), depletion and failed robots. ``data.py`` reads the store, ``encode.py`` packs
the columns, ``assets/`` holds the page, ``live.py`` streams a run being simulated to it
(``abm run CONFIG --live``, served by ``analysis.serve``).
"""

from __future__ import annotations

import html
import json
import re
from importlib import resources
from pathlib import Path
from typing import Any

import duckdb

from analysis.view.data import ViewError, first_run_with_trajectories, run_chunk

__all__ = ["ViewError", "first_run_with_trajectories", "page_html", "run_chunk", "run_html",
           "write_view"]


def _asset(name: str) -> str:
    return resources.files("analysis.view").joinpath("assets", name).read_text("utf-8")


def page_html(chunk: dict[str, Any]) -> str:
    """The page for one chunk (see ``encode.py``): the template with CSS, JS and data."""
    meta = chunk.get("meta", {})
    title = f"abm view: run {meta.get('run_id', '?')} ({meta.get('experiment', '?')})"
    # JSON inside <script>: "</" must not close the element early
    data = json.dumps(chunk, separators=(",", ":"), allow_nan=False).replace("</", "<\\/")
    parts = {"__TITLE__": html.escape(title), "__CSS__": _asset("view.css"),
             "__JS__": _asset("view.js"), "__DATA__": data}
    return re.sub("|".join(parts), lambda m: parts[m.group(0)], _asset("view.html"))


def run_html(con: duckdb.DuckDBPyConnection, run_id: str, compress: bool = True,
             contacts: bool = True) -> str:
    """The page of one recorded run of the database behind ``con``."""
    return page_html(run_chunk(con, run_id, compress=compress, contacts=contacts))


def write_view(con: duckdb.DuckDBPyConnection, run_id: str | None, out: str | Path,
               compress: bool = True, contacts: bool = True) -> Path:
    """Write the page of ``run_id`` (default: the first run with trajectories) to ``out``."""
    out = Path(out)
    if out.suffix.lower() not in (".html", ".htm"):
        raise ViewError(f"--out: expected an .html file, got {out.name!r}")
    if run_id is None:
        run_id = first_run_with_trajectories(con)
    text = run_html(con, run_id, compress=compress, contacts=contacts)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(text, encoding="utf-8")
    return out
