"""Paper section 5: Figs. catEvo, catBox and supplementary S6."""

from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
import seaborn as sns

from abm.store import Store, read_sql_file
from analysis import stats
from analysis.figures.style import save, setup

PAPER_P_S = 0.001
R0_COLOURS = {0.2: "#1b9e77", 0.3: "#d95f02", 0.4: "#7570b3"}


def evolution_table(store: Store, step: float = 200.0) -> pd.DataFrame:
    data = store.query(read_sql_file("category_evolution.sql"), {"step": step})
    if data.empty:
        raise ValueError("catEvo: the database holds no finished category-game run")
    return data


def outcome_table(store: Store) -> pd.DataFrame:
    data = store.query(read_sql_file("category_outcomes.sql"))
    if data.empty:
        raise ValueError("catBox: the database holds no finished category-game run")
    return data


def _colour(r0: float) -> str:
    return R0_COLOURS.get(round(r0, 6), "#444444")


def _evolution_panel(ax, data: pd.DataFrame, p_s: float) -> None:
    sel = data[data.p_s == p_s]
    for r0, g in sel.groupby("r0"):
        ax.plot(g.t, g.words, "-", color=_colour(r0), label=f"words, $r_0$={r0:g}")
        ax.plot(g.t, g.categories, ":", color=_colour(r0), lw=2,
                label=f"categories, $r_0$={r0:g}")
    ax.set_yscale("log")
    ax.set_xlabel("t (s)")
    ax.set_title(f"$P_s$ = {p_s:g}")


def draw_cat_evo(store: Store, out: Path) -> list[Path]:
    """Fig. catEvo: distinct words (solid) and categories per robot (dotted) over time,
    per r0, at P_s = 0.001."""
    setup()
    data = evolution_table(store)
    p_s = min(data.p_s.unique(), key=lambda p: abs(p - PAPER_P_S))
    fig, ax = plt.subplots(figsize=(7, 4.5))
    _evolution_panel(ax, data, p_s)
    ax.set_ylabel("distinct words; categories per robot")
    ax.legend(fontsize=8, ncol=2)
    fig.suptitle("Words and categories in the swarm (Fig. catEvo)")
    fig.tight_layout()
    return save(fig, out, "catEvo")


def draw_s6(store: Store, out: Path) -> list[Path]:
    """Fig. S6: catEvo for every P_s."""
    setup()
    data = evolution_table(store)
    values = sorted(data.p_s.unique())
    fig, axes = plt.subplots(1, len(values), squeeze=False, sharey=True,
                             figsize=(4 * len(values), 4))
    for ax, p_s in zip(axes[0], values, strict=True):
        _evolution_panel(ax, data, p_s)
    axes[0, 0].set_ylabel("distinct words; categories per robot")
    axes[0, -1].legend(fontsize=7, ncol=1)
    fig.suptitle("Words and categories in the swarm, every $P_s$ (Fig. S6)")
    fig.tight_layout()
    return save(fig, out, "S6")


def km_medians(ax, data: pd.DataFrame, column: str, order: list, hue_order: list) -> dict:
    """On a catBox time panel, each (r0, P_s) cell's Kaplan-Meier median of ``column``
    with the unconverged runs censored at their end (black diamonds; a triangle at t_max
    where half the runs or more never converged), and in the title the converged runs
    over all runs of each cell. Returns {(r0, P_s): median}."""
    h = len(hue_order)
    out, texts = {}, []
    for k, r in enumerate(order):
        cells = []
        for j, p in enumerate(hue_order):
            sel = data[(data.r0 == r) & (data.P_s == p)]
            if sel.empty:
                continue
            done = sel[column].notna().to_numpy()
            km = stats.km_median(np.where(done, sel[column], sel.t_end), done)
            x = k + (j - (h - 1) / 2) * 0.8 / h
            m = km.median.estimate
            out[(r, p)] = m
            if np.isfinite(m):
                ax.plot(x, m, "D", color="black", ms=4, zorder=5)
            else:
                ax.plot(x, float(sel.t_max.max()), "^", color="black", ms=5, zorder=5)
            cells.append(f"{int(done.sum())}/{len(sel)}")
        texts.append(f"$r_0$={r}: " + ",".join(cells))
    ax.set_title("black: Kaplan-Meier median (triangle: above t_max); converged/runs per "
                 "$P_s$: " + "  ".join(texts), fontsize=6)
    return out


def draw_cat_box(store: Store, out: Path) -> list[Path]:
    """Fig. catBox: convergence times, position error and final radius against r0 and P_s
    (boxes: the converged runs' times; black marks: the Kaplan-Meier median of every run,
    the unconverged ones censored at their end; the title gives converged / all runs)."""
    setup()
    data = outcome_table(store)
    data = data.assign(P_s=data.p_s.map(lambda p: f"{p:g}"), r0=data.r0.map(lambda r: f"{r:g}"))
    order = sorted(data.r0.unique(), key=float)
    hue_order = sorted(data.P_s.unique(), key=float)
    panels = [("t_cat_conv", "category convergence time (s)"),
              ("t_word_conv", "word convergence time (s)"),
              ("final_position_error", "position error (m)"),
              ("final_radius", "final radius (m)")]
    fig, axes = plt.subplots(2, 2, figsize=(11, 8))
    for ax, (column, label) in zip(axes.ravel(), panels, strict=True):
        sns.boxplot(data=data, x="r0", y=column, hue="P_s", order=order, hue_order=hue_order,
                    ax=ax, fliersize=2)
        ax.set_xlabel("$r_0$ (m)")
        ax.set_ylabel(label)
        if column.startswith("t_"):
            km_medians(ax, data, column, order, hue_order)
        if column == "final_radius":
            for k, r in enumerate(order):
                ax.hlines(float(r), k - 0.45, k + 0.45, colors="black", linestyles="dotted")
        if ax is not axes[0, 0]:
            ax.get_legend().remove()
    axes[0, 0].legend(title="$P_s$", fontsize=8)
    fig.suptitle("Effects of $r_0$ and $P_s$ (Fig. catBox)")
    fig.tight_layout()
    return save(fig, out, "catBox")
