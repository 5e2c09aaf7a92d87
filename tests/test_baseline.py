"""The golden baseline (abm/baseline.py): seeded runs give exactly the stored tables.

Fails on any change of behaviour and prints what changed. When a change of results is
intended, regenerate with `make baseline` in its own commit saying why (docs/extending.md).
"""

from __future__ import annotations

import pyarrow as pa
import pytest

from abm import baseline


@pytest.fixture(scope="module")
def current():
    return baseline.compute(stored=baseline.load())


def test_every_scenario_matches_the_stored_baseline(current):
    lines = baseline.drift(baseline.load(), current)
    extra = baseline.additions(baseline.load(), current)
    assert not lines, ("the engine's results changed:\n" + "\n".join(lines)
                       + ("\n(additions: " + "; ".join(extra) + ")" if extra else ""))


def test_the_scenarios_cover_every_table_of_the_schema(current):
    from abm.store import schema_columns

    written = {t for digest in current.values() for t in digest["tables"]}
    assert set(schema_columns()) - {"abm_schema", "sweep_progress"} <= written


def test_a_digest_ignores_row_order_and_wall_clock_but_not_values():
    a = pa.table({"run_id": ["x", "x"], "t": [1.0, 2.0], "wall_s": [0.1, 0.2]})
    b = pa.table({"run_id": ["y", "y"], "t": [2.0, 1.0], "wall_s": [9.0, 9.0]})
    c = pa.table({"run_id": ["x", "x"], "t": [1.0, 2.000001], "wall_s": [0.1, 0.2]})
    d = pa.table({"run_id": ["x", "x"], "t": [1.0, 2.0 + 1e-13], "wall_s": [0.1, 0.2]})
    assert baseline.table_digest(a) == baseline.table_digest(b)
    assert baseline.table_digest(a) != baseline.table_digest(c)
    assert baseline.table_digest(a) == baseline.table_digest(d)  # last-bit noise


def test_drift_names_the_table_and_column_that_changed(current):
    name = next(iter(current))
    snap = current[name]["tables"]["snapshots"]
    fewer = {**snap, "rows": -1}
    other = {**snap, "sha256": "0", "per_column": {**snap["per_column"], "n_a": "x"}}
    for fake, expected in ((fewer, "rows"), (other, "same row count, other rows (columns n_a)")):
        changed = {**current, name: {**current[name],
                                     "tables": {**current[name]["tables"], "snapshots": fake}}}
        lines = baseline.drift(current, changed)
        assert any(line.startswith(f"{name}.snapshots: {expected}") for line in lines)


def test_an_added_column_is_an_addition_not_a_change():
    old = pa.table({"t": [1.0, 2.0]})
    new = pa.table({"t": [1.0, 2.0], "extra": [5, 6]})
    stored = baseline.table_digest(old, "x")
    assert baseline.table_digest(new, "x", stored["columns"])["sha256"] == stored["sha256"]
    assert baseline.table_digest(new, "x")["sha256"] != stored["sha256"]
