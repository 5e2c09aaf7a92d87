"""Fig. ``nss_end``: how the swarm splits between the sources over time (paper Fig. 2)."""

from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from abm.store import Store, read_sql_file
from analysis.figures.style import condition_label, save, setup

PAPER_TIMES = (1000.0, 2000.0, 6000.0, 12000.0)


def nss_times(store: Store) -> list[float]:
    """The paper's snapshot times that every foraging-only run reached."""
    t_max = store.query(
        "SELECT min(t_end) FROM runs WHERE status = 'ok' AND game = 'none' AND locked = 'none'"
    ).iloc[0, 0]
    if t_max is None or pd.isna(t_max):
        return []
    times = [t for t in PAPER_TIMES if t <= t_max]
    if len(times) < 2:
        every = store.query("SELECT min(snapshot_every_s) FROM runs").iloc[0, 0]
        times = sorted({round(t_max / 2 / every) * every, float(np.floor(t_max / every) * every)})
    return times


def nss_data(store: Store, times: list[float]) -> pd.DataFrame:
    return store.query(read_sql_file("nss_end.sql"), {"times": times})


def draw_nss_end(store: Store, out: Path) -> list[Path]:
    """Committed to A (y) against committed to B (x), per run, at several times; inset:
    histogram of runs over the percentage committed to A. One row per condition."""
    setup()
    times = nss_times(store)
    data = nss_data(store, times) if times else pd.DataFrame()
    if data.empty:
        raise ValueError("nss_end: the database holds no finished foraging-only run (game none)")
    conditions = data[["p_rho", "p_sigma"]].drop_duplicates().sort_values(
        ["p_sigma", "p_rho"], ascending=[False, True]).to_numpy()
    fig, axes = plt.subplots(len(conditions), len(times), squeeze=False,
                             figsize=(3.2 * len(times), 3.2 * len(conditions)),
                             sharex=True, sharey=True)
    for i, (p_rho, p_sigma) in enumerate(conditions):
        cond = data[(data.p_rho == p_rho) & (data.p_sigma == p_sigma)]
        n_runs = cond.run_id.nunique()
        for j, t in enumerate(times):
            ax = axes[i, j]
            _panel(ax, cond[cond.t == t])
            if i == 0:
                ax.set_title(f"t = {t:g} s")
            if j == 0:
                ax.set_ylabel(f"{condition_label(p_rho, p_sigma)}  ({n_runs} runs)\n"
                              "% committed to A")
            if i == len(conditions) - 1:
                ax.set_xlabel("% committed to B")
    fig.suptitle("Distribution of the swarm between the sources (Fig. nss_end)", y=1.0)
    fig.tight_layout()
    return save(fig, out, "nss_end")


def _panel(ax, snap: pd.DataFrame) -> None:
    ax.plot([0, 100], [100, 0], ls="--", lw=0.8, color="grey", zorder=1)
    counts = snap.groupby(["pct_a", "pct_b"]).size().reset_index(name="n")
    ax.scatter(counts.pct_b, counts.pct_a, s=12 + 10 * counts.n, alpha=0.55,
               color="#3b6ea8", edgecolor="none", zorder=2)
    ax.set_xlim(-4, 104)
    ax.set_ylim(-4, 104)
    ax.set_aspect("equal")
    inset = ax.inset_axes([0.56, 0.56, 0.42, 0.42])
    inset.hist(snap.pct_a, bins=np.linspace(0, 100, 11), color="#3b6ea8", alpha=0.8)
    inset.set_xlim(0, 100)
    inset.set_xticks([0, 50, 100])
    inset.tick_params(labelsize=6, length=2, pad=1)
    inset.set_xlabel("% A", fontsize=6, labelpad=0)
    inset.set_facecolor("white")
