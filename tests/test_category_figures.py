"""Figs. catEvo, S6 and catBox, and sql/category_evolution.sql, against the snapshots and
runs of a small category-game database."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from abm.store import Store, read_sql_file
from analysis.figures import category, draw


def evolution_by_hand(store: Store, step: float) -> pd.DataFrame:
    """Mean distinct words and categories per robot over the runs of each (r0, P_s) on a
    grid of ``step`` s; a run that stopped keeps its last snapshot."""
    runs = store.query("SELECT run_id, r0, p_s, t_max FROM runs WHERE game_kind = 'category'")
    snaps = store.query("SELECT run_id, t, n_words, n_categories_mean FROM snapshots "
                        "ORDER BY run_id, t")
    rows = []
    for run in runs.itertuples():
        s = snaps[snaps.run_id == run.run_id]
        grid = np.arange(0.0, run.t_max + 1, step)
        last = s.iloc[np.searchsorted(s.t.to_numpy(), grid, side="right") - 1]
        rows.append(pd.DataFrame({"r0": run.r0, "p_s": run.p_s, "t": grid,
                                  "words": last.n_words.to_numpy(),
                                  "categories": last.n_categories_mean.to_numpy()}))
    every = pd.concat(rows)
    return every.groupby(["r0", "p_s", "t"]).agg(
        runs=("words", "size"), words=("words", "mean"), categories=("categories", "mean")
    ).reset_index()


@pytest.fixture(scope="module")
def expected(small_paper_db):
    with Store(small_paper_db, read_only=True) as store:
        return evolution_by_hand(store, 200.0)


def test_category_evolution_query_equals_the_snapshots(small_paper_db):
    with Store(small_paper_db, read_only=True) as store:
        got = store.query(read_sql_file("category_evolution.sql"), {"step": 500})
        want = evolution_by_hand(store, 500.0)
    assert len(got) == len(want) > 0
    assert (got.runs.to_numpy() == want.runs.to_numpy()).all()
    np.testing.assert_allclose(got[["r0", "p_s", "t", "words", "categories"]].to_numpy(float),
                               want[["r0", "p_s", "t", "words", "categories"]].to_numpy(float),
                               rtol=1e-12)
    # words proliferate and then fall in some condition: the curve is not flat
    assert (want.groupby(["r0", "p_s"]).words.max() > want.groupby(["r0", "p_s"]).words.last()
            ).any()


@pytest.fixture
def figures(monkeypatch):
    """The figure objects the draw functions save (before they are closed)."""
    drawn = {}
    save = category.save

    def keep(fig, out, name):
        drawn[name] = fig
        return save(fig, out, name)

    monkeypatch.setattr(category, "save", keep)
    return drawn


def _lines(ax) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    return {line.get_label(): (np.asarray(line.get_xdata(), float),
                               np.asarray(line.get_ydata(), float)) for line in ax.lines}


def test_cat_evo_and_s6_plot_the_mean_curves(small_paper_db, tmp_path, figures, expected):
    with Store(small_paper_db, read_only=True) as store:
        paths = draw("catEvo", store, tmp_path) + draw("S6", store, tmp_path)
    assert all(p.exists() and p.stat().st_size > 10_000 for p in paths)
    panels = [(figures["catEvo"].axes[0], 0.001)]
    s6 = [ax for ax in figures["S6"].axes if ax.lines]
    assert len(s6) == 2  # one panel per P_s
    panels += list(zip(s6, (0.001, 0.002), strict=True))
    for ax, p_s in panels:
        lines = _lines(ax)
        for r0 in (0.3, 0.4):
            want = expected[np.isclose(expected.r0, r0) & np.isclose(expected.p_s, p_s)]
            for what in ("words", "categories"):
                x, y = lines[f"{what}, $r_0$={r0:g}"]
                np.testing.assert_allclose(x, want.t.to_numpy())
                np.testing.assert_allclose(y, want[what].to_numpy(), rtol=1e-12)


def test_cat_box_counts_the_converged_runs(small_paper_db, tmp_path, figures):
    with Store(small_paper_db, read_only=True) as store:
        paths = draw("catBox", store, tmp_path)
        runs = store.query("SELECT r0, p_s, t_cat_conv, t_word_conv, t_end FROM runs "
                           "WHERE game_kind = 'category'")
    assert any(p.suffix == ".png" and p.stat().st_size > 20_000 for p in paths)
    axes = figures["catBox"].axes
    from analysis import stats

    for ax, column in ((axes[0], "t_cat_conv"), (axes[1], "t_word_conv")):
        counts = runs.groupby(["r0", "p_s"])[column].agg(["count", "size"])
        want = "  ".join(f"$r_0$={r0:g}: " + ",".join(
            f"{int(counts.loc[(r0, p), 'count'])}/{int(counts.loc[(r0, p), 'size'])}"
            for p in (0.001, 0.002)) for r0 in (0.3, 0.4))
        assert ax.get_title() == ("black: Kaplan-Meier median (triangle: above t_max); "
                                  f"converged/runs per $P_s$: {want}")
        # the black marks are the KM medians of every run, the unconverged censored
        marks = [line for line in ax.lines if line.get_marker() in ("D", "^")]
        assert len(marks) == 4
        for line, (r0, p) in zip(marks, [(0.3, 0.001), (0.3, 0.002), (0.4, 0.001),
                                         (0.4, 0.002)], strict=True):
            g = runs[np.isclose(runs.r0, r0) & np.isclose(runs.p_s, p)]
            done = g[column].notna().to_numpy()
            m = stats.km_median(np.where(done, g[column], g.t_end), done).median.estimate
            y = float(line.get_ydata()[0])
            assert (y == pytest.approx(m)) if np.isfinite(m) else line.get_marker() == "^"
    # the final-radius panel marks r0 itself
    segments = np.concatenate([c.get_segments() for c in axes[3].collections
                               if hasattr(c, "get_segments") and len(c.get_segments())])
    flat = {round(float(s[0][1]), 6) for s in segments if np.isclose(s[0][1], s[1][1])}
    assert {0.3, 0.4} <= flat
