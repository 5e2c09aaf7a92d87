"""Paper section 3: Figs. cv, cvSpread, disco and supplementary S1, S2, S3.

Layout as in the paper: top row the classic game, bottom row the spatial game; bars
colour-coded by class (OO, OX, XO, XX). Class counts are sums of the class weights, so a
run split by the tie rules counts half in two classes.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from abm.store import Store, read_sql_file
from analysis.figures.style import CLASS_COLOURS, condition_name, save, setup

CLASSES = ["OO", "OX", "XO", "XX"]
GAMES = ["classic", "spatial"]
PAPER_P_S = 0.001
ORIGINS = {"Cr-Un": "#d95f02", "Cr-Co": "#1b9e77", "Re-Un": "#fdb863", "Re-Co": "#80cdc1"}


def _main_p_s(values) -> float:
    """The paper's P_s = 0.001 if the database has it, else the closest one it has."""
    values = sorted(set(values))
    return min(values, key=lambda p: abs(np.log(p / PAPER_P_S)))


def _need(data: pd.DataFrame, what: str) -> None:
    if data.empty:
        raise ValueError(f"{what}: the database holds no finished classic or spatial run")


def _class_bars(ax, row: pd.Series | None, title: str) -> float:
    """Bars of the four classes with their counts; returns the highest bar."""
    counts = [0.0] * 4 if row is None else [float(row[c.lower()]) for c in CLASSES]
    bars = ax.bar(CLASSES, counts, color=[CLASS_COLOURS[c] for c in CLASSES])
    for bar, value in zip(bars, counts, strict=True):
        ax.annotate(f"{value:g}", (bar.get_x() + bar.get_width() / 2, value),
                    xytext=(0, 2), textcoords="offset points", ha="center", va="bottom",
                    fontsize=8)
    note = "no runs" if row is None else f"{sum(counts):g} of {int(row['runs'])} runs classified"
    ax.set_title(f"{title}\n{note}", fontsize=9)
    return max(counts)


def _grid(n_rows: int, n_cols: int, width: float = 3.0, height: float = 2.8):
    return plt.subplots(n_rows, n_cols, squeeze=False, figsize=(width * n_cols, height * n_rows),
                        sharey=True)


def _legend(fig, labels: list[str], colours: list[str]) -> None:
    handles = [plt.Rectangle((0, 0), 1, 1, color=c) for c in colours]
    fig.legend(handles, labels, loc="lower center", ncol=len(labels), fontsize=9,
               frameon=False, bbox_to_anchor=(0.5, 0.0))


def _finish(fig, axes, top: float, title: str) -> None:
    axes[0, 0].set_ylim(0, max(top, 1.0) * 1.15)  # shared by every panel
    fig.suptitle(title)
    fig.tight_layout(rect=(0, 0.04, 1, 1))


def _at_main_p_s(data: pd.DataFrame, block, title: str, width: float = 3.0):
    """A figure at the paper's P_s: one column per cross-inhibition condition.
    ``block(fig, axes, data, conditions, p_s_values, col_of, label_of)`` draws the panels."""
    p_s = _main_p_s(data.p_s)
    conditions = sorted(data.p_sigma.unique())  # weak first
    fig, axes = _grid(2, len(conditions), width=width)
    top = block(fig, axes, data, conditions, [p_s], lambda ps, _: conditions.index(ps),
                lambda ps, p: f"{condition_name(ps)}")
    _finish(fig, axes, top, title.format(p_s=p_s))
    return fig


def _per_condition(data: pd.DataFrame, block, title: str, name: str, out: Path,
                   width: float = 3.0) -> list[Path]:
    """One supplementary figure per cross-inhibition condition: one column per P_s."""
    p_s_values = sorted(data.p_s.unique())
    paths = []
    for p_sigma in sorted(data.p_sigma.unique()):
        fig, axes = _grid(2, len(p_s_values), width=width)
        top = block(fig, axes, data, [p_sigma], p_s_values,
                    lambda _, p: p_s_values.index(p), lambda ps, p: f"$P_s$={p:g}")
        _finish(fig, axes, top, title.format(condition=condition_name(p_sigma)))
        paths += save(fig, out, f"{name}_{condition_name(p_sigma)}")
    return paths


# ---------------------------------------------------------------------------------------
# cv and S1
# ---------------------------------------------------------------------------------------
def class_table(store: Store) -> pd.DataFrame:
    data = store.query(read_sql_file("cv.sql"))
    _need(data, "cv")
    return data


def _draw_cv_block(fig, axes, data: pd.DataFrame, conditions, p_s_values, col_of,
                   label_of) -> float:
    top = 0.0
    for i, game in enumerate(GAMES):
        for p_sigma in conditions:
            for p_s in p_s_values:
                j = col_of(p_sigma, p_s)
                sel = data[(data.game == game) & (data.p_sigma == p_sigma) & (data.p_s == p_s)]
                ax = axes[i, j]
                top = max(top, _class_bars(ax, sel.iloc[0] if len(sel) else None,
                                           f"{game}, {label_of(p_sigma, p_s)}"))
                if j == 0:
                    ax.set_ylabel("runs")
    return top


def draw_cv(store: Store, out: Path) -> list[Path]:
    """Fig. cv: class distribution at P_s = 0.001, weak and strong cross-inhibition."""
    setup()
    fig = _at_main_p_s(class_table(store), _draw_cv_block,
                       "Last two words by class (Fig. cv, $P_s$ = {p_s:g})")
    return save(fig, out, "cv")


def draw_s1(store: Store, out: Path) -> list[Path]:
    """Fig. S1: class distributions for every P_s; (a) weak, (b) strong."""
    setup()
    return _per_condition(class_table(store), _draw_cv_block,
                          "Last two words by class, {condition} cross-inhibition (Fig. S1)",
                          "S1", out)


# ---------------------------------------------------------------------------------------
# cvSpread and S2
# ---------------------------------------------------------------------------------------
BINS = [0.0, 0.1, 0.2, 0.3, 0.4]


def _spread_panel(ax, sel: pd.DataFrame) -> float:
    """Stacked class bars per split bin, the number of runs over each; returns the top."""
    bottom = np.zeros(len(BINS))
    by_bin = sel.set_index("split_bin").reindex(BINS)
    for cls in CLASSES:
        values = by_bin[cls.lower()].fillna(0.0).to_numpy(dtype=float)
        ax.bar(np.arange(len(BINS)), values, bottom=bottom, color=CLASS_COLOURS[cls],
               label=cls, width=0.8)
        bottom += values
    counts = by_bin["runs"].fillna(0).to_numpy(dtype=int)
    for k, n in enumerate(counts):
        ax.annotate(str(n), (k, bottom[k]), xytext=(0, 2), textcoords="offset points",
                    ha="center", va="bottom", fontsize=8)
    ax.set_xticks(np.arange(len(BINS)))
    ax.set_xticklabels([f"{b:.1f}-{b + 0.1:.1f}" for b in BINS], fontsize=6)
    return float(bottom.max())


def spread_table(store: Store) -> pd.DataFrame:
    data = store.query(read_sql_file("cv_spread.sql"))
    _need(data, "cvSpread")
    return data


def _draw_spread(fig, axes, data, conditions, p_s_values, col_of, label_of) -> float:
    top = 0.0
    for i, game in enumerate(GAMES):
        for p_sigma in conditions:
            for p_s in p_s_values:
                j = col_of(p_sigma, p_s)
                sel = data[(data.game == game) & (data.p_sigma == p_sigma) & (data.p_s == p_s)]
                ax = axes[i, j]
                top = max(top, _spread_panel(ax, sel))
                ax.set_title(f"{game}, {label_of(p_sigma, p_s)}", fontsize=9)
                if j == 0:
                    ax.set_ylabel("runs")
                if i == 1:
                    ax.set_xlabel(r"$P_X / (P_O + P_X)$ at convergence")
    _legend(fig, CLASSES, [CLASS_COLOURS[c] for c in CLASSES])
    return top


def draw_cv_spread(store: Store, out: Path) -> list[Path]:
    """Fig. cvSpread: class against the split of the swarm at convergence, P_s = 0.001."""
    setup()
    fig = _at_main_p_s(spread_table(store), _draw_spread,
                       "Class of the last two words against the split at convergence\n"
                       "(Fig. cvSpread, $P_s$ = {p_s:g})", width=3.6)
    return save(fig, out, "cvSpread")


def draw_s2(store: Store, out: Path) -> list[Path]:
    """Fig. S2: cvSpread for every P_s; (a) weak, (b) strong."""
    setup()
    return _per_condition(spread_table(store), _draw_spread,
                          "Class against the split at convergence, {condition} "
                          "cross-inhibition (Fig. S2)", "S2", out, width=3.6)


# ---------------------------------------------------------------------------------------
# disco and S3
# ---------------------------------------------------------------------------------------
def origin_table(store: Store, step: float = 50.0) -> pd.DataFrame:
    t_max = store.query("SELECT max(t_max) AS t FROM runs WHERE game_kind = 'naming'"
                        ).t[0]
    if t_max is None or pd.isna(t_max):
        _need(pd.DataFrame(), "disco")
    data = store.query(read_sql_file("first_word_origin.sql"), {"step": step, "t_max": t_max})
    _need(data, "disco")
    return data


def _draw_origin(data: pd.DataFrame, p_sigma: float, title: str):
    p_s_values = sorted(data.p_s.unique())
    sel = data[data.p_sigma == p_sigma]
    # show the time until (almost) every robot of every condition holds a word
    total = sel.groupby(["game", "p_s", "t"]).fraction.sum().reset_index()
    done = total[total.fraction >= 0.99].groupby(["game", "p_s"]).t.min()
    t_end = float(done.max()) if len(done) else float(sel.t.max())
    fig, axes = _grid(2, len(p_s_values), width=3.2)
    for i, game in enumerate(GAMES):
        for j, p_s in enumerate(p_s_values):
            ax = axes[i, j]
            cond = sel[(sel.game == game) & (sel.p_s == p_s)]
            if len(cond):
                wide = cond.pivot(index="t", columns="origin", values="fraction")
                wide = wide.reindex(columns=list(ORIGINS)).fillna(0.0)
                ax.stackplot(wide.index, *(wide[o] for o in ORIGINS),
                             colors=list(ORIGINS.values()), labels=list(ORIGINS))
            ax.set_xlim(0, t_end)
            ax.set_title(f"{game}, $P_s$={p_s:g}", fontsize=9)
            if j == 0:
                ax.set_ylabel("fraction of robots with a word")
            if i == 1:
                ax.set_xlabel("t (s)")
    _legend(fig, list(ORIGINS), list(ORIGINS.values()))
    axes[0, 0].set_ylim(0, 1)
    fig.suptitle(title)
    fig.tight_layout(rect=(0, 0.04, 1, 1))
    return fig


def draw_disco(store: Store, out: Path) -> list[Path]:
    """Fig. disco: origin of each robot's first word over time, weak cross-inhibition."""
    setup()
    data = origin_table(store)
    p_sigma = min(data.p_sigma.unique())  # the weak condition (or the weakest present)
    fig = _draw_origin(data, p_sigma, f"Origin of the first word, "
                       f"{condition_name(p_sigma)} cross-inhibition (Fig. disco)")
    return save(fig, out, "disco")


def draw_s3(store: Store, out: Path) -> list[Path]:
    """Fig. S3: origin of the first word over time, every condition."""
    setup()
    data = origin_table(store)
    paths = []
    for p_sigma in sorted(data.p_sigma.unique()):
        name = condition_name(p_sigma)
        fig = _draw_origin(data, p_sigma, f"Origin of the first word, {name} "
                           "cross-inhibition (Fig. S3)")
        paths += save(fig, out, f"S3_{name}")
    return paths
