"""analysis/beyond.py: the statistics of docs/model.md §15.3, and a generated page whose
numbers are the database's."""

from __future__ import annotations

import re

import numpy as np
import pytest

from abm.config import build_experiment
from abm.store import Store
from abm.sweep import sweep
from analysis import beyond


def test_speed_up_is_the_ratio_of_medians_with_a_paired_interval():
    rng = np.random.default_rng(0)
    plain = rng.uniform(1000, 3000, 40)
    s = beyond.speed_up(plain, plain / 2.0, rng)
    assert s.ratio == pytest.approx(2.0) and (s.low, s.high) == pytest.approx((2.0, 2.0))
    assert (s.faster, s.slower) == (40, 0) and s.sign_p < 1e-10
    # unpaired noise: the interval covers the true ratio 1 and is not degenerate
    s = beyond.speed_up(rng.uniform(1000, 3000, 40), rng.uniform(1000, 3000, 40), rng)
    assert s.low < 1.0 < s.high and s.high - s.low > 0.1


def test_a_censored_run_sorts_last_and_a_median_stays_exact_below_half_censored():
    values = np.array([5.0, 1.0, np.inf, 3.0, 2.0])
    assert beyond.median(values) == 3.0  # the same as with any value above 5 for the inf
    assert beyond.median(np.array([1.0, np.inf, np.inf])) == np.inf
    s = beyond.speed_up(np.array([1.0, 2.0, 3.0]), np.array([np.inf, np.inf, 3.0]),
                        np.random.default_rng(1))
    assert s.ratio == 0.0 and (s.faster, s.slower) == (0, 2)


def test_class_shares_are_weight_sums_over_classified_runs():
    w = np.array([[1, 0, 0, 0], [0, 0.5, 0.5, 0], [np.nan] * 4, [0, 0, 0, 1]], dtype=float)
    assert beyond.class_shares(w) == pytest.approx([1 / 3, 1 / 6, 1 / 6, 1 / 3])
    derived = beyond._with_derived(beyond.class_shares(w))
    assert derived[4:] == pytest.approx([1 / 2, 1 / 3])  # first O, complete


def test_the_page_reports_the_databases_numbers(tmp_path):
    db = tmp_path / "beyond.duckdb"
    specs = []
    for name, options in (("beyond_plain", {}),
                          ("beyond_frequency", {"speaker_choice": "frequency"})):
        exp = build_experiment({"experiment": name, "game": "classic", "p_s": 0.002,
                                "t_max": 6000, **options}, name, seeds=3)
        specs += exp.run_specs()
    sweep(specs, db, workers=1, progress=False)
    figures, page = tmp_path / "figures", tmp_path / "page.md"
    written = beyond.write(db, figures, page)
    assert {p.name for p in written} >= {"speedup.png", "convergence.png", "classes.png",
                                         "page.md"}
    text = page.read_text()
    with Store(db, read_only=True) as store:
        truth = store.query(
            "SELECT experiment, count(*) n, count(*) FILTER (converged) c, "
            "median(t_conv) FILTER (converged) t, "
            "(SELECT median(g) FROM (SELECT count(*) g FROM games WHERE games.run_id IN "
            " (SELECT run_id FROM runs r2 WHERE r2.experiment = runs.experiment) "
            " GROUP BY run_id)) games "
            "FROM runs GROUP BY experiment")
    assert (truth.c == truth.n).all()  # all converged: plain medians
    for row in truth.itertuples():
        lab = beyond.label(row.experiment)
        line = next(ln for ln in text.splitlines()
                    if re.match(rf"\| classic \| strong \| {re.escape(lab)} \|", ln))
        cells = [c.strip() for c in line.strip("|").split("|")]
        assert cells[3] == f"{row.c} / {row.n}"
        assert cells[4] == f"{row.t:.0f}" and cells[5] == f"{row.games:.0f}"
    plain = truth.set_index("experiment")
    ratio = plain.t["beyond_plain"] / plain.t["beyond_frequency"]
    assert f"| {ratio:.2f} (" in text  # the speed-up in time, from the same medians
    assert "frequency-biased speaking (exponent 1, no decay)" in text
