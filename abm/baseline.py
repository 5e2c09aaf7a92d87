"""The golden baseline: table digests of a handful of seeded runs (``make baseline``).

Each scenario is a short run covering one part of the engine (foraging, abandonment, both
naming games, the category game, contacts, trajectories, avoidance, the per-step scheme,
depth visits, locked populations). For every table a run writes, the baseline keeps the
row count and a hash of its sorted rows; wall-clock, provenance and identity columns are
left out (they say when, where and under which name a run was made, not what it did).
Floats are hashed at 10 significant digits, so a refactor that reorders an addition passes
and any real change of behaviour fails.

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

# Columns that do not describe what a run did: its name (run_id, experiment, the config
# copy) and when, where and how fast it was made.
NOT_BEHAVIOUR = frozenset({
    "run_id", "experiment", "config_json", "code_version", "wall_s", "n_events", "swept",
    "game_kind",
    "started_at", "host", "python_version", "packages",
}) | frozenset(CONFIG_KEYS)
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


def table_digest(table: pa.Table) -> dict[str, Any]:
    """Row count and a hash of the sorted rows of a table (behaviour columns only)."""
    df = table.to_pandas()
    columns = sorted(c for c in df.columns if c not in NOT_BEHAVIOUR)
    if not columns or df.empty:
        return {"rows": len(df), "sha256": hashlib.sha256(",".join(columns).encode()).hexdigest()}
    text = pd.DataFrame({c: _column_text(df[c]) for c in columns})
    rows = sorted("\x1f".join(r) for r in text.itertuples(index=False, name=None))
    digest = hashlib.sha256(",".join(columns).encode())
    for row in rows:
        digest.update(row.encode())
        digest.update(b"\n")
    return {"rows": len(df), "sha256": digest.hexdigest()}


def scenario_digest(name: str) -> dict[str, Any]:
    """Digests of every table of one scenario's run, and its key summaries."""
    from abm.simulation import run

    config, seed = scenario_config(SCENARIOS[name])
    result = run(config, seed, experiment=f"baseline_{name}")
    summary = {k: _plain(result.summary.get(k)) for k in KEY_SUMMARY if k in result.summary}
    return {"tables": {t: table_digest(tab) for t, tab in sorted(result.tables.items())},
            "summary": summary}


def _plain(value: Any) -> Any:
    if isinstance(value, np.generic):
        return value.item()
    return value


def compute(names: list[str] | None = None) -> dict[str, Any]:
    return {name: scenario_digest(name) for name in (names or list(SCENARIOS))}


def load(path: Path = BASELINE_PATH) -> dict[str, Any]:
    return json.loads(Path(path).read_text())


def drift(stored: Mapping[str, Any], current: Mapping[str, Any]) -> list[str]:
    """Every difference between two baselines, one line each (empty: identical)."""
    lines = []
    for name in sorted(set(stored) | set(current)):
        if name not in current or name not in stored:
            lines.append(f"{name}: scenario {'removed' if name not in current else 'added'}")
            continue
        a, b = stored[name]["tables"], current[name]["tables"]
        for table in sorted(set(a) | set(b)):
            if table not in b or table not in a:
                lines.append(f"{name}.{table}: table {'gone' if table not in b else 'new'}")
            elif a[table] != b[table]:
                what = (f"rows {a[table]['rows']} -> {b[table]['rows']}"
                        if a[table]["rows"] != b[table]["rows"] else "same row count, other rows")
                lines.append(f"{name}.{table}: {what}")
        sa, sb = stored[name].get("summary", {}), current[name].get("summary", {})
        changed = [f"{k} {sa.get(k)!r} -> {sb.get(k)!r}" for k in sorted(set(sa) | set(sb))
                   if sa.get(k) != sb.get(k) and k != "n_events"]
        if changed and any(line.startswith(f"{name}.") for line in lines):
            lines.append(f"{name}: " + "; ".join(changed))
    return lines


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m abm.baseline",
                                     description=__doc__.splitlines()[0])
    parser.add_argument("--write", action="store_true",
                        help="regenerate tests/baseline/digests.json")
    args = parser.parse_args(argv)
    current = compute()
    if args.write:
        BASELINE_PATH.parent.mkdir(parents=True, exist_ok=True)
        BASELINE_PATH.write_text(json.dumps(current, indent=1, sort_keys=True) + "\n")
        print(f"wrote {len(current)} scenarios to {BASELINE_PATH}")
        return 0
    lines = drift(load(), current)
    print("\n".join(lines) if lines else "baseline unchanged")
    return 1 if lines else 0


if __name__ == "__main__":
    sys.exit(main())
