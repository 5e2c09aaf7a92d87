"""The games log (abm/speaking.GamesLog) keeps every row as it was appended."""

from __future__ import annotations

import numpy as np

from abm.speaking import GamesLog


def test_rows_read_back_and_become_the_same_columns_across_blocks():
    rng = np.random.default_rng(0)
    log = GamesLog()
    rows = []
    for i in range(2 * GamesLog.BLOCK + 17):
        row = (float(i) * 0.1, int(rng.integers(10000)), int(rng.integers(10000)),
               int(rng.integers(2**40)), ["success", "failure", "merge_success"][i % 3],
               i % 3, (i + 1) % 3, bool(i % 2), bool(i % 5 == 0), *rng.normal(size=4).tolist())
        rows.append(row)
        log.append(row)
    assert len(log) == len(rows)
    assert log[0] == rows[0] and log[-1] == rows[-1] and log[GamesLog.BLOCK] == rows[GamesLog.BLOCK]
    assert log == rows
    cols = list(zip(*rows, strict=True))
    for k in (0, 1, 2, 3, 9, 10, 11, 12):
        assert np.array_equal(log.array(k), np.asarray(cols[k]))
    names = log.outcome_names()
    assert [names[c] for c in log.array(4)] == list(cols[4])
    log.append(rows[0])  # the log grows on after its columns were read
    assert len(log) == len(rows) + 1 and log[-1] == rows[0]


def test_rows_appended_in_place_then_settled_equal_rows_appended_one_by_one():
    rng = np.random.default_rng(1)
    one, bulk = GamesLog(), GamesLog()
    for step in range(700):  # steps of 0 to 24 games: blocks fill in the middle of a step
        append = bulk.rows().append
        for _ in range(int(rng.integers(25))):
            row = (step * 0.1, int(rng.integers(50)), int(rng.integers(50)),
                   int(rng.integers(2**62)), ["success", "failure"][int(rng.integers(2))],
                   0, 1, True, False, *rng.random(4).tolist())
            one.append(row)
            append(row)
        bulk.settle()
        assert len(bulk.rows()) < GamesLog.BLOCK
    assert len(one) == len(bulk) > 2 * GamesLog.BLOCK and list(bulk) == list(one)
    for k in range(GamesLog.N_FIELDS):
        assert np.array_equal(bulk.array(k), one.array(k))
    assert bulk.outcome_names() == one.outcome_names()
