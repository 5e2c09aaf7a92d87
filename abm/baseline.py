"""The golden baseline: table digests of a handful of seeded runs (``make baseline``).

Each scenario is a short run covering one part of the engine (foraging, abandonment, both
naming games, the category game, contacts, trajectories, avoidance, the per-step scheme,
depth visits, locked populations, a swarm of 300 on the scaled arena with lost messages,
the options of who may hear). For every table a run writes, the baseline keeps the
row count and a hash of its sorted rows; wall-clock, provenance and identity columns are
left out (they say when, where and under which name a run was made, not what it did).
Floats are hashed at 10 significant digits, so a refactor that reorders an addition passes
and any real change of behaviour fails. Digests are compared over the stored columns: a
table or column added since is reported as an addition, not as a change.

``tests/test_baseline.py`` recomputes every digest and prints what changed.
Regenerate on purpose, in its own commit saying why: ``make baseline``.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import sys
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import pyarrow as pa

from abm.config import CONFIG_KEYS, default_config

BASELINE_PATH = Path(__file__).resolve().parent.parent / "tests" / "baseline" / "digests.json"

# Columns that do not describe what a run did: its name (run_id, experiment, and in the
# runs table the configuration, which the run id already names) and when, where and how
# fast it was made.
NOT_BEHAVIOUR = frozenset({
    "run_id", "experiment", "config_json", "code_version", "wall_s", "n_events", "swept",
    "started_at", "host", "python_version", "packages",
})
RUNS_IDENTITY = frozenset(CONFIG_KEYS) | {"game_kind"}
# Summary columns printed beside a drift, to help read it.
KEY_SUMMARY = ("t_end", "n_a_end", "n_b_end", "n_u_end", "n_words_created", "converged",
               "t_conv", "class", "t_cat_conv", "n_events")
SIGNIFICANT_DIGITS = 10

SCENARIOS: dict[str, dict[str, Any]] = {
    "foraging_strong": {"seed": 1, "t_max": 3000.0},
    "foraging_weak_abandonment": {"seed": 2, "t_max": 3000.0, "p_sigma": 0.1,
                                  "p_alpha": 0.0005},
    "classic": {"seed": 3, "t_max": 4000.0, "game": "classic", "p_s": 0.002},
    "spatial_weak": {"seed": 4, "t_max": 4000.0, "game": "spatial", "p_s": 0.002,
                     "p_sigma": 0.1},
    "category": {"seed": 5, "t_max": 4000.0, "game": "category", "r0": 0.4, "p_s": 0.002,
                 "p_sigma": 0.0},
    "contacts_trajectories": {"seed": 6, "t_max": 1500.0, "game": "spatial", "p_s": 0.002,
                              "record_contacts": True, "record_trajectories": True},
    "avoidance": {"seed": 7, "t_max": 400.0, "avoidance": True,
                  "record_trajectories": True},
    "per_step_depth": {"seed": 8, "t_max": 1500.0, "interaction": "per_step",
                       "visit": "depth"},
    "locked": {"seed": 9, "t_max": 1200.0, "locked": "committed", "locked_p": 10,
               "record_contacts": True},
    # the spatial index's queries, steps of several speakers, lost messages
    "scaled_n300_loss": {"seed": 10, "t_max": 800.0, "n_robots": 300,
                         "arena_scale": "density", "game": "classic", "p_s": 0.003,
                         "message_loss": 0.3},
    # who may hear: uncommitted hearers only, speakers hearing, failed robots
    "speaking_options": {"seed": 11, "t_max": 1500.0, "game": "spatial", "p_s": 0.02,
                         "uncommitted_play": "hear", "hear_while_speaking": True,
                         "failure_fraction": 0.3, "failure_at": 600.0},
}


def scenario_config(overrides: Mapping[str, Any]):
    """The configuration and seed of one scenario."""
    values = dict(overrides)
    seed = values.pop("seed")
    return default_config().replace(**values), seed


def _column_text(column: pd.Series) -> pd.Series:
    """A column as comparable text: floats at SIGNIFICANT_DIGITS, NULL as an empty field."""
    if pd.api.types.is_float_dtype(column):
        values = column.to_numpy(dtype=float)
        text = np.char.mod(f"%.{SIGNIFICANT_DIGITS - 1}e", values)
        text = np.where(np.isnan(values), "", text)
        return pd.Series(text, index=column.index).str.replace("-0.000000000e+00",
                                                               "0.000000000e+00")
    return column.astype(object).where(column.notna(), "").astype(str)


def behaviour_columns(table: pa.Table, name: str) -> list[str]:
    """The columns of a table that describe what the run did."""
    skip = NOT_BEHAVIOUR | (RUNS_IDENTITY if name == "runs" else frozenset())
    return sorted(c for c in table.column_names if c not in skip)


def table_digest(table: pa.Table, name: str = "",
                 columns: list[str] | None = None) -> dict[str, Any]:
    """Row count and a hash of the sorted rows of a table, over its behaviour columns (or
    over ``columns``: those of a stored digest, so that a column added since does not
    count as a change), with one hash per column to say which changed."""
    if columns is None:
        columns = behaviour_columns(table, name)
    df = table.select([c for c in columns if c in table.column_names]).to_pandas()
    text = pd.DataFrame({c: _column_text(df[c]) if c in df.columns else pd.Series(
        ["<absent>"] * len(df), dtype=object) for c in columns})
    digest = hashlib.sha256(",".join(columns).encode())
    for row in sorted("\x1f".join(r) for r in text.itertuples(index=False, name=None)):
        digest.update(row.encode())
        digest.update(b"\n")
    per_column = {c: hashlib.sha256("\n".join(sorted(text[c])).encode()).hexdigest()[:16]
                  for c in columns}
    return {"rows": len(df), "columns": columns, "sha256": digest.hexdigest(),
            "per_column": per_column}


def scenario_tables(name: str) -> tuple[dict[str, pa.Table], dict[str, Any]]:
    """The tables and key summaries of one scenario's run."""
    from abm.simulation import run

    config, seed = scenario_config(SCENARIOS[name])
    result = run(config, seed, experiment=f"baseline_{name}")
    summary = {k: _plain(result.summary.get(k)) for k in KEY_SUMMARY if k in result.summary}
    return result.tables, summary


def scenario_digest(name: str, stored: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """Digests of every table of one scenario's run (over the stored digests' columns when
    given), its key summaries, and the columns it has beyond the stored ones."""
    tables, summary = scenario_tables(name)
    stored_tables = (stored or {}).get("tables", {})
    digests, added = {}, {}
    for t, tab in sorted(tables.items()):
        old = stored_tables.get(t, {}).get("columns")
        digests[t] = table_digest(tab, t, old)
        if old is not None:
            new = [c for c in behaviour_columns(tab, t) if c not in old]
            if new:
                added[t] = new
    return {"tables": digests, "summary": summary, "added_columns": added}


def _plain(value: Any) -> Any:
    if isinstance(value, np.generic):
        return value.item()
    return value


def compute(names: list[str] | None = None,
            stored: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """Every scenario's digests (over the columns of ``stored``, when comparing)."""
    stored = stored or {}
    return {name: scenario_digest(name, stored.get(name)) for name in (names or list(SCENARIOS))}


def load(path: Path = BASELINE_PATH) -> dict[str, Any]:
    return json.loads(Path(path).read_text())


def drift(stored: Mapping[str, Any], current: Mapping[str, Any]) -> list[str]:
    """Every change of results between two baselines, one line each (empty: identical).
    Additions (a new table, a new column) are not changes: see ``additions``."""
    lines = []
    for name in sorted(set(stored) | set(current)):
        if name not in current or name not in stored:
            lines.append(f"{name}: scenario {'removed' if name not in current else 'added'}")
            continue
        a, b = stored[name]["tables"], current[name]["tables"]
        for table in sorted(a):
            if table not in b:
                lines.append(f"{name}.{table}: table gone")
            elif (a[table]["rows"], a[table]["sha256"]) != (b[table]["rows"], b[table]["sha256"]):
                if a[table]["rows"] != b[table]["rows"]:
                    what = f"rows {a[table]['rows']} -> {b[table]['rows']}"
                else:
                    cols = [c for c, h in a[table].get("per_column", {}).items()
                            if b[table]["per_column"].get(c) != h]
                    what = "same row count, other rows" + (f" (columns {', '.join(cols)})"
                                                           if cols else "")
                lines.append(f"{name}.{table}: {what}")
        sa, sb = stored[name].get("summary", {}), current[name].get("summary", {})
        changed = [f"{k} {sa.get(k)!r} -> {sb.get(k)!r}" for k in sorted(set(sa) & set(sb))
                   if sa.get(k) != sb.get(k) and k != "n_events"]
        if changed and any(line.startswith(f"{name}.") for line in lines):
            lines.append(f"{name}: " + "; ".join(changed))
    return lines


def additions(stored: Mapping[str, Any], current: Mapping[str, Any]) -> list[str]:
    """Tables and columns the current runs write beyond the stored baseline."""
    lines = []
    for name in sorted(set(stored) & set(current)):
        for table in sorted(set(current[name]["tables"]) - set(stored[name]["tables"])):
            lines.append(f"{name}.{table}: new table")
        for table, cols in sorted(current[name].get("added_columns", {}).items()):
            lines.append(f"{name}.{table}: new columns {', '.join(cols)}")
    return lines


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m abm.baseline",
                                     description=__doc__.splitlines()[0])
    parser.add_argument("--write", action="store_true",
                        help="regenerate tests/baseline/digests.json")
    args = parser.parse_args(argv)
    stored = None if args.write else load()
    current = compute(stored=stored)
    if args.write:
        BASELINE_PATH.parent.mkdir(parents=True, exist_ok=True)
        BASELINE_PATH.write_text(json.dumps(current, indent=1, sort_keys=True) + "\n")
        print(f"wrote {len(current)} scenarios to {BASELINE_PATH}")
        return 0
    lines = drift(stored, current)
    print("\n".join(lines) if lines else "baseline unchanged")
    extra = additions(stored, current)
    if extra:
        print("additions (not changes; `make baseline` records them):\n" + "\n".join(extra))
    return 1 if lines else 0


if __name__ == "__main__":
    sys.exit(main())
