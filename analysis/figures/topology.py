"""Paper section 4: Figs. neigh, xChange and supplementary S4."""

from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
from matplotlib.colors import LogNorm

from abm.store import Store, read_sql_file
from analysis.figures.style import condition_name, save, setup

NEIGH_FROM_S = 1000.0  # measure after warm-up and the first exploitation loops
CROSS_SECTIONS = (3, 22)
KIND_COLOURS = {"all": "#1f5fbf", "same": "#7b3294", "other": "#1b9e77"}
KIND_LABELS = {"all": "whole swarm", "same": "within sub-populations",
               "other": "between sub-populations"}
RATE_COLOURS = {"within": "#7b3294", "between": "#1b9e77", "moves": "#d95f02"}
RATE_LABELS = {"within": "games within", "between": "games between",
               "moves": "robots moving between"}


# ---------------------------------------------------------------------------------------
# neigh
# ---------------------------------------------------------------------------------------
def neighbourhood_table(store: Store, visit: str | None = None) -> pd.DataFrame:
    """P_Sigma(|N| = n) for every locked condition of the database, for one visit geometry
    (default: ``uniform`` when the database has it, else the one it has, e.g. the
    ``depth`` variant)."""
    t_to = store.query("SELECT min(t_end) AS t FROM runs WHERE status = 'ok' AND "
                       "record_contacts AND locked <> 'none'").t[0]
    if t_to is None or pd.isna(t_to):
        raise ValueError("neigh: the database holds no locked-population run with contacts")
    t_from = min(NEIGH_FROM_S, t_to / 2)
    data = neighbourhood_of(store, t_from, float(t_to))
    if visit is None:
        present = sorted(data.visit.unique())
        visit = "uniform" if "uniform" in present or not present else present[0]
    data = data[data.visit == visit]
    if data.empty:
        raise ValueError(f"neigh: no locked-population run with visit = {visit}")
    return data


def neighbourhood_summary(data: pd.DataFrame) -> pd.DataFrame:
    """One row per locked condition (locked, locked_p, visit) of a ``neighbourhood.sql``
    result: P(no neighbour of the other population), the mean number of neighbours of the
    own population and in all, and P(5 or more neighbours) in all and of the own
    population."""

    def row(g: pd.DataFrame) -> pd.Series:
        other, same, every = (g[g.kind == k] for k in ("other", "same", "all"))
        return pd.Series({
            "p_no_other": float(other[other.n == 0].probability.sum()) if len(other) else np.nan,
            "mean_same": float((same.n * same.probability).sum()) if len(same) else np.nan,
            "mean_all": float((every.n * every.probability).sum()),
            "p_5_or_more": float(every[every.n >= 5].probability.sum()),
            "p_5_or_more_same": float(same[same.n >= 5].probability.sum()),
        })

    keys = ["locked", "locked_p", "visit"]
    return (data.groupby(keys, dropna=False)[["kind", "n", "probability"]].apply(row)
            .reset_index().sort_values(keys, ignore_index=True))


_CACHE: dict[tuple, pd.DataFrame] = {}


def neighbourhood_of(store: Store, t_from: float, t_to: float) -> pd.DataFrame:
    """The neighbourhood query (heavy: a sweep over every contact end point), computed once
    per database state and window (the figure and the report both need it)."""
    path = store.path.resolve()
    runs = tuple(store.query("SELECT count(*) AS n, coalesce(sum(hash(run_id)), 0) AS h "
                             "FROM runs").iloc[0])  # a subset of the runs is another state
    key = (str(path), path.stat().st_mtime_ns, runs, t_from, t_to)
    if key not in _CACHE:
        _CACHE.clear()
        _CACHE[key] = store.query(read_sql_file("neighbourhood.sql"),
                                  {"t_from": t_from, "t_to": t_to})
    return _CACHE[key].copy()


def _heatmap(ax, committed: pd.DataFrame, kind: str, n_max: int, n_robots: int):
    """P_Sigma(|N| = n) over the split |P_A| = 0..N (the runs' N) and n = 0..n_max."""
    table = committed[committed.kind == kind].pivot_table(
        index="n", columns="locked_p", values="probability", fill_value=0.0)
    table = table.reindex(index=np.arange(n_max + 1), columns=np.arange(n_robots + 1),
                          fill_value=0.0)
    image = ax.imshow(np.ma.masked_equal(table.to_numpy(), 0.0), origin="lower", aspect="auto",
                      cmap="viridis", norm=LogNorm(vmin=1e-4, vmax=1.0),
                      extent=(-0.5, n_robots + 0.5, -0.5, n_max + 0.5))
    for p in CROSS_SECTIONS:
        ax.axvline(p, color="white", ls="--", lw=1)
    ax.set_xlabel(r"$|\mathcal{P}_s| = |P_A|$")
    ax.set_ylabel(r"$|\mathcal{N}|$")
    ax.set_title(KIND_LABELS[kind])
    return image


def draw_neigh(store: Store, out: Path) -> list[Path]:
    """Fig. neigh: neighbourhood sizes within and between the locked sub-populations."""
    setup()
    data = neighbourhood_table(store)
    committed = data[data.locked == "committed"]
    exploring = data[(data.locked == "exploring") & (data.kind == "all")]
    if committed.empty:
        raise ValueError("neigh: no locked committed runs")
    n_max = int(min(committed[committed.probability > 1e-4].n.max(), 20))
    n_robots = int(store.query("SELECT max(n_robots) AS n FROM runs WHERE status = 'ok' AND "
                               "locked = 'committed' AND record_contacts").n[0])
    fig = plt.figure(figsize=(11, 8.5), layout="constrained")
    grid = fig.add_gridspec(2, 2, height_ratios=[1.1, 1])
    image = None
    tops = [fig.add_subplot(grid[0, col]) for col in range(2)]
    for ax, kind in zip(tops, ("same", "other"), strict=True):
        image = _heatmap(ax, committed, kind, n_max, n_robots)
    fig.colorbar(image, ax=tops, shrink=0.8, location="right",
                 label=r"$P_\Sigma(|\mathcal{N}| = n)$")
    for col, p in enumerate(CROSS_SECTIONS):
        ax = fig.add_subplot(grid[1, col])
        cut = committed[committed.locked_p == p]
        for kind in ("all", "same", "other"):
            line = cut[cut.kind == kind].sort_values("n")
            ax.plot(line.n, line.probability, "-o", ms=3, color=KIND_COLOURS[kind],
                    label=KIND_LABELS[kind])
        if len(exploring):
            ref = exploring.sort_values("n")
            ax.plot(ref.n, ref.probability, ":", color=KIND_COLOURS["all"], lw=2,
                    label="whole swarm exploring")
        ax.set_yscale("log")
        ax.set_ylim(1e-4, 1.2)
        ax.set_xlim(-0.5, n_max + 0.5)
        ax.set_xlabel(r"$|\mathcal{N}| = n$")
        ax.set_ylabel(r"$P_\Sigma(|\mathcal{N}| = n)$")
        ax.set_title(rf"$|\mathcal{{P}}_s| = {p}$")
        if col == 0:
            ax.legend(fontsize=8)
    visit = committed.visit.iloc[0]
    fig.suptitle("Neighbourhood sizes with locked populations (Fig. neigh"
                 + (")" if visit == "uniform" else f", {visit} visits)"))
    return save(fig, out, "neigh")


# ---------------------------------------------------------------------------------------
# xChange and S4
# ---------------------------------------------------------------------------------------
def exchange_table(store: Store, window: float = 250.0) -> pd.DataFrame:
    data = store.query(read_sql_file("exchange_rates.sql"), {"window": window})
    if data.empty:
        raise ValueError("xChange: the database holds no finished classic or spatial run")
    return data


def _draw_exchange(data: pd.DataFrame, game: str, title: str, min_share: float = 0.1):
    """Rates over time per condition; a window is drawn while at least ``min_share`` of
    its condition's runs are still running (runs stop at convergence)."""
    sel = data[data.game == game]
    started = sel.groupby(["p_sigma", "p_s"]).runs.transform("max")
    sel = sel[sel.runs >= min_share * started]
    if sel.empty:
        raise ValueError(f"xChange: no {game} runs")
    conditions = sorted(sel.p_sigma.unique(), reverse=True)  # strong on top
    p_s_values = sorted(sel.p_s.unique())
    fig, axes = plt.subplots(len(conditions), len(p_s_values), squeeze=False, sharex=True,
                             sharey=True, figsize=(3.3 * len(p_s_values), 2.8 * len(conditions)))
    for i, p_sigma in enumerate(conditions):
        for j, p_s in enumerate(p_s_values):
            ax = axes[i, j]
            cond = sel[(sel.p_sigma == p_sigma) & (sel.p_s == p_s)]
            for kind, colour in RATE_COLOURS.items():
                line = cond[cond.kind == kind].sort_values("t")
                ax.plot(line.t, line.rate.where(line.rate > 0), color=colour,
                        label=RATE_LABELS[kind])
            ax.set_yscale("log")
            ax.set_title(f"{condition_name(p_sigma)}, $P_s$={p_s:g}", fontsize=9)
            if i == len(conditions) - 1:
                ax.set_xlabel("t (s)")
            if j == 0:
                ax.set_ylabel("events per second")
    handles = [plt.Line2D([], [], color=c) for c in RATE_COLOURS.values()]
    fig.legend(handles, list(RATE_LABELS.values()), loc="lower center", ncol=3, fontsize=9,
               frameon=False)
    fig.suptitle(title)
    fig.tight_layout(rect=(0, 0.05, 1, 1))
    return fig


def draw_xchange(store: Store, out: Path) -> list[Path]:
    """Fig. xChange: rates of games within and between sub-populations and of robots
    moving between them, spatial game."""
    setup()
    fig = _draw_exchange(exchange_table(store), "spatial", "Games within and between "
                         "sub-populations, and robots moving (Fig. xChange, spatial game)")
    return save(fig, out, "xChange")


def draw_s4(store: Store, out: Path) -> list[Path]:
    """Fig. S4: the same rates for the classic game."""
    setup()
    fig = _draw_exchange(exchange_table(store), "classic", "Games within and between "
                         "sub-populations, and robots moving (Fig. S4, classic game)")
    return save(fig, out, "S4")
