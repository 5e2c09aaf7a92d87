"""Beyond the paper: frequency-biased speaking and quorum sensing against the plain
minimal naming game (docs/model.md §15.3). ``make beyond-language`` runs
``configs/beyond/*.yaml`` (N = 50 on the paper's arena) and ``make
beyond-language-scaled`` runs ``configs/beyond/scaled/*.yaml`` (N = 1000 on the scaled
arena, docs/model.md §1.1) into the same database; either then calls this module, which
reads the database and writes the figures and ``docs/results_beyond.md``. Every number of
that page is computed here from the database; none is typed.

Variants and swarms: an experiment ``beyond_X`` is the variant ``X``; an experiment
``beyond_X_nN`` is the same variant in another swarm (its suffix only keeps the names,
and so ``abm run --replace``, of the two sets of runs apart). The runs are split by
swarm (``n_robots``, ``arena_scale``): each swarm gets its own tables and figures, its
variants compared with its own plain game, and the speed-ups of the swarms are drawn side
by side (``speedup_by_n``).

Statistics:

* Convergence (docs/model.md §7.1): the time is ``t_conv`` (seconds since the run's start,
  warm-up included) and the games are the played games (rows of the ``games`` table,
  ignored ones included) up to convergence. A run that has not converged by ``t_max`` is
  right-censored, recorded as +inf: with one censoring time for all runs, the sample
  median is exact while fewer than half of the runs are censored, and +inf otherwise
  (shown as "> t_max").
* Speed-up of a variant: median of the plain game / median of the variant (above 1: the
  variant is faster), with a 95 % percentile interval from a paired bootstrap over seeds
  (the variants share seeds: common random numbers). Also the number of seeds in which the
  variant converged first, with a two-sided sign test (ties left out).
* Classes of the last two words (docs/model.md §7.5): class shares are sums of the class
  weights over the classified runs; intervals and the differences from the plain game
  come from the same paired bootstrap over seeds.
"""

from __future__ import annotations

import argparse
import os
import re
import sys
from dataclasses import dataclass
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.lines  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
import matplotlib.ticker  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
from scipy import stats  # noqa: E402

from abm.config import PAPER_N  # noqa: E402
from abm.store import Store  # noqa: E402
from analysis.figures.style import CLASS_COLOURS, condition_name, save, setup  # noqa: E402
from analysis.trajectories import run_world  # noqa: E402

PLAIN = "beyond_plain"
ORDER = ("beyond_plain", "beyond_frequency", "beyond_frequency_decay", "beyond_quorum",
         "beyond_frequency_quorum")
CLASSES = ("oo", "ox", "xo", "xx")
BOOTSTRAP = 4000
SEED = 20240601  # the bootstrap's own generator: the page is the same at every rebuild
# defaults relative to the working folder (the repository, for `make beyond-language`)
DB = Path("results") / "beyond" / "language.duckdb"
FIGURES = Path("docs") / "figures" / "beyond"
PAGE = Path("docs") / "results_beyond.md"

def _shown(path: Path) -> str:
    """A path as the page shows it: relative to the working folder when inside it."""
    path = Path(path)
    cwd = Path.cwd()
    return str(path.resolve().relative_to(cwd) if path.resolve().is_relative_to(cwd) else path)


RUNS_SQL = """
SELECT r.run_id, r.experiment, r.seed, r.game, r.p_sigma, r.p_rho, r.p_s, r.n_robots,
       r.area_radius, r.source_distance, r.arena_scale, r.t_max, r.wall_s,
       r.code_version, r.config_json,
       r.speaker_choice, r.speaker_exponent, r.frequency_decay, r.quorum, r.quorum_window,
       r.converged, r.t_conv, r.n_words_created,
       r.w_oo AS oo, r.w_ox AS ox, r.w_xo AS xo, r.w_xx AS xx,
       coalesce(g.games, 0) AS games, coalesce(g.ignored, 0) AS ignored
FROM runs r
LEFT JOIN (SELECT run_id, count(*) AS games,
                  count(*) FILTER (outcome = 'ignored') AS ignored
           FROM games GROUP BY run_id) g USING (run_id)
WHERE r.status = 'ok' AND r.game_kind = 'naming' AND r.experiment LIKE 'beyond_%'
ORDER BY r.experiment, r.game, r.p_sigma DESC, r.seed
"""


def variant_of(experiment: str) -> str:
    """The variant an experiment runs: its name without a swarm suffix ``_nN``."""
    return re.sub(r"_n\d+$", "", experiment)


def load(store: Store) -> pd.DataFrame:
    """One row per run of the beyond experiments, with its games and censored times.
    Column ``experiment`` holds the variant (``variant_of``), ``experiment_name`` the
    stored name."""
    runs = store.query(RUNS_SQL)
    runs["experiment_name"] = runs.experiment
    runs["experiment"] = runs.experiment.map(variant_of)
    runs["arena_scale"] = runs.arena_scale.fillna("none")
    converged = runs.converged.fillna(False).astype(bool)
    runs["converged"] = converged
    runs["time"] = runs.t_conv.where(converged, np.inf).astype(float)
    runs["games_to_conv"] = runs.games.astype(float).where(converged, np.inf)
    runs["condition"] = runs.p_sigma.map(condition_name)
    return runs


@dataclass(frozen=True)
class Swarm:
    """The runs of one swarm: its size and its arena (docs/model.md §1.1)."""

    n_robots: int
    arena_scale: str

    @property
    def paper(self) -> bool:
        """The paper's swarm: N = 50 on the paper's arena."""
        return self.arena_scale == "none" and self.n_robots == PAPER_N

    @property
    def suffix(self) -> str:
        """Of its figures' names: none for the paper's swarm."""
        if self.paper:
            return ""
        return f"_n{self.n_robots}" + {"density": "", "similar": "_similar"}.get(
            self.arena_scale, "_unscaled")

    @property
    def title(self) -> str:
        arena = {"density": "the scaled arena", "similar": "the similar arena"}.get(
            self.arena_scale, "the paper's arena")
        return f"N = {self.n_robots} on {arena}"

    def of(self, runs: pd.DataFrame) -> pd.DataFrame:
        return runs[(runs.n_robots == self.n_robots) & (runs.arena_scale == self.arena_scale)]


def swarms(runs: pd.DataFrame) -> list[Swarm]:
    """The swarms present: the paper's first, then the paper's arena, then by N."""
    keys = runs[["n_robots", "arena_scale"]].drop_duplicates()
    found = [Swarm(int(n), str(a)) for n, a in keys.itertuples(index=False)]
    return sorted(found, key=lambda s: (not s.paper, s.arena_scale != "none", s.n_robots))


def variants(runs: pd.DataFrame) -> list[str]:
    """The experiments present, plain first, then in the order of ``ORDER``."""
    present = list(dict.fromkeys(runs.experiment))
    return [e for e in ORDER if e in present] + sorted(e for e in present if e not in ORDER)


def describe(row: pd.Series) -> str:
    """The options of a variant, from its configuration columns."""
    parts = []
    if row.speaker_choice == "frequency":
        decay = (f", decay {row.frequency_decay:g}/s" if row.frequency_decay > 0
                 else ", no decay")
        parts.append(f"frequency-biased speaking (exponent {row.speaker_exponent:g}{decay})")
    if row.quorum < 1:
        parts.append(f"quorum: share > {row.quorum:g} of the last {row.quorum_window:d} "
                     "games as hearer")
    return "; ".join(parts) if parts else "plain minimal naming game (uniform choice, no quorum)"


def label(experiment: str) -> str:
    return experiment.removeprefix("beyond_").replace("_", " + ")


# ---------------------------------------------------------------------------------------
# statistics
# ---------------------------------------------------------------------------------------
def median(values: np.ndarray, axis: int | None = None) -> np.ndarray:
    """The sample median; +inf (censored) values sort last, so a median is finite while
    fewer than half of the values are censored."""
    return np.median(values, axis=axis)


def _interval(samples: np.ndarray) -> tuple[float, float]:
    """The 2.5 % and 97.5 % quantiles of bootstrap samples (no interpolation, so +inf and
    0 stay exact); NaN when some resample is undefined (inf / inf)."""
    if np.isnan(samples).any():
        return float("nan"), float("nan")
    low, high = np.quantile(samples, [0.025, 0.975], method="inverted_cdf")
    return float(low), float(high)


def _resamples(n: int, rng: np.random.Generator) -> np.ndarray:
    return rng.integers(n, size=(BOOTSTRAP, n))


@dataclass(frozen=True)
class SpeedUp:
    """Ratio of medians plain / variant with its paired-bootstrap interval, and the sign
    test of which of each seed's pair converged first."""

    ratio: float
    low: float
    high: float
    faster: int   # seeds where the variant converged first
    slower: int   # seeds where the plain game converged first
    sign_p: float


def speed_up(plain: np.ndarray, variant: np.ndarray, rng: np.random.Generator) -> SpeedUp:
    """``plain`` and ``variant`` aligned by seed (+inf: not converged)."""
    with np.errstate(invalid="ignore", divide="ignore"):
        ratio = float(median(plain) / median(variant))
        idx = _resamples(len(plain), rng)
        samples = median(plain[idx], axis=1) / median(variant[idx], axis=1)
    low, high = _interval(samples)
    faster = int((variant < plain).sum())
    slower = int((variant > plain).sum())
    n = faster + slower
    p = float(stats.binomtest(faster, n, 0.5).pvalue) if n else float("nan")
    return SpeedUp(ratio, low, high, faster, slower, p)


def class_shares(weights: np.ndarray) -> np.ndarray:
    """Shares of OO, OX, XO, XX over classified runs (rows; NaN rows are unclassified)."""
    w = np.nan_to_num(weights)
    total = w.sum()
    return w.sum(axis=0) / total if total > 0 else np.full(4, np.nan)


def _bootstrap_shares(weights: np.ndarray, idx: np.ndarray) -> np.ndarray:
    """Class shares for each resample of rows: (BOOTSTRAP, 4)."""
    w = np.nan_to_num(weights)[idx]           # (B, n, 4)
    sums = w.sum(axis=1)                      # (B, 4)
    totals = sums.sum(axis=1, keepdims=True)
    with np.errstate(invalid="ignore"):
        return sums / totals


# ---------------------------------------------------------------------------------------
# tables
# ---------------------------------------------------------------------------------------
def _paired(runs: pd.DataFrame, experiment: str, game: str, p_sigma: float,
            column: str) -> tuple[np.ndarray, np.ndarray]:
    """The plain game's and ``experiment``'s values of one cell, aligned by seed."""
    cell = runs[(runs.game == game) & (runs.p_sigma == p_sigma)]
    a = cell[cell.experiment == PLAIN].set_index("seed")[column]
    b = cell[cell.experiment == experiment].set_index("seed")[column]
    seeds = a.index.intersection(b.index)
    return a.loc[seeds].to_numpy(dtype=float), b.loc[seeds].to_numpy(dtype=float)


def cells(runs: pd.DataFrame) -> list[tuple[str, float]]:
    """(game, p_sigma) pairs, strong before weak."""
    keys = runs[["game", "p_sigma"]].drop_duplicates()
    return sorted(((g, float(p)) for g, p in keys.itertuples(index=False)),
                  key=lambda k: (k[0], -k[1]))


def convergence_table(runs: pd.DataFrame, seed: int = SEED) -> pd.DataFrame:
    """Per game, condition and variant: runs, converged, median time and games to
    convergence, speed-up factors (time and games) with intervals and sign tests."""
    rng = np.random.default_rng(seed)
    rows = []
    for game, p_sigma in cells(runs):
        for exp in variants(runs):
            sel = runs[(runs.game == game) & (runs.p_sigma == p_sigma) & (runs.experiment == exp)]
            if sel.empty:
                continue
            row = {"game": game, "condition": condition_name(p_sigma), "p_sigma": p_sigma,
                   "experiment": exp, "runs": len(sel), "converged": int(sel.converged.sum()),
                   "t_max": float(sel.t_max.max()),
                   "median_time": float(median(sel.time.to_numpy())),
                   "median_games": float(median(sel.games_to_conv.to_numpy())),
                   "ignored_per_run": float(sel.ignored.mean())}
            for what, column in (("time", "time"), ("games", "games_to_conv")):
                if exp == PLAIN:
                    continue
                plain, var = _paired(runs, exp, game, p_sigma, column)
                if len(plain) == 0:
                    continue
                s = speed_up(plain, var, rng)
                row |= {f"speedup_{what}": s.ratio, f"speedup_{what}_low": s.low,
                        f"speedup_{what}_high": s.high, f"faster_{what}": s.faster,
                        f"slower_{what}": s.slower, f"sign_p_{what}": s.sign_p}
            rows.append(row)
    return pd.DataFrame(rows)


def class_table(runs: pd.DataFrame, pooled: bool = False, seed: int = SEED) -> pd.DataFrame:
    """Class shares (OO, OX, XO, XX, first letter O = OO + OX, complete = OX + XO) with
    bootstrap intervals, and their differences from the plain game (paired by seed). With
    ``pooled``, per game over both conditions (resampling seeds within each condition)."""
    rng = np.random.default_rng(seed)
    groups = ([(g, None) for g in sorted(runs.game.unique())] if pooled else cells(runs))
    rows = []
    for game, p_sigma in groups:
        scope = runs[runs.game == game]
        if p_sigma is not None:
            scope = scope[scope.p_sigma == p_sigma]
        strata = sorted(scope.p_sigma.unique())
        plain_w = _stacked(scope, PLAIN, strata)
        for exp in variants(runs):
            w = _stacked(scope, exp, strata)
            if w is None:
                continue
            idx = _stratified(w[1], strata, rng)
            point = _with_derived(class_shares(w[0]))
            boot = _with_derived(_bootstrap_shares(w[0], idx))
            row = {"game": game,
                   "condition": "both" if p_sigma is None else condition_name(p_sigma),
                   "experiment": exp, "classified": int((~np.isnan(w[0][:, 0])).sum())}
            paired = (exp != PLAIN and plain_w is not None
                      and np.array_equal(plain_w[1], w[1]))
            if paired:
                diff = boot - _with_derived(_bootstrap_shares(plain_w[0], idx))
                diff_point = point - _with_derived(class_shares(plain_w[0]))
            for k, name in enumerate(("OO", "OX", "XO", "XX", "first_O", "complete")):
                low, high = _interval(boot[:, k]) if not np.isnan(boot[:, k]).any() else (
                    float("nan"), float("nan"))
                row |= {name: point[k], f"{name}_low": low, f"{name}_high": high}
                if paired:
                    dl, dh = _interval(diff[:, k]) if not np.isnan(diff[:, k]).any() else (
                        float("nan"), float("nan"))
                    row |= {f"d_{name}": diff_point[k], f"d_{name}_low": dl,
                            f"d_{name}_high": dh}
            rows.append(row)
    return pd.DataFrame(rows)


def _stacked(scope: pd.DataFrame, exp: str, strata: list) -> tuple[np.ndarray, np.ndarray] | None:
    """Class weights of one variant's runs (rows ordered by condition, then seed) and the
    (condition, seed) keys of those rows."""
    sel = scope[scope.experiment == exp].sort_values(["p_sigma", "seed"])
    if sel.empty:
        return None
    keys = sel[["p_sigma", "seed"]].to_numpy(dtype=float)
    return sel[list(CLASSES)].to_numpy(dtype=float), keys


def _stratified(keys: np.ndarray, strata: list, rng: np.random.Generator) -> np.ndarray:
    """Bootstrap row indices resampling seeds within each condition (``keys``: the rows'
    (condition, seed))."""
    parts = []
    for p in strata:
        rows = np.flatnonzero(keys[:, 0] == p)
        parts.append(rows[rng.integers(len(rows), size=(BOOTSTRAP, len(rows)))])
    return np.concatenate(parts, axis=1)


def _with_derived(shares: np.ndarray) -> np.ndarray:
    """OO, OX, XO, XX and then OO + OX (first letter O) and OX + XO (complete)."""
    s = np.atleast_2d(shares)
    out = np.concatenate([s, s[:, [0]] + s[:, [1]], s[:, [1]] + s[:, [2]]], axis=1)
    return out[0] if np.ndim(shares) == 1 else out


# ---------------------------------------------------------------------------------------
# figures
# ---------------------------------------------------------------------------------------
COLOURS = {"beyond_plain": "#444444", "beyond_frequency": "#1f77b4",
           "beyond_frequency_decay": "#2ca02c", "beyond_quorum": "#d62728",
           "beyond_frequency_quorum": "#9467bd"}


def _colour(exp: str) -> str:
    return COLOURS.get(exp, "#8c564b")


TICKS = (0.25, 0.5, 0.75, 0.9, 1.0, 1.1, 1.25, 1.5, 2.0, 4.0)


def _log_axis(ax, what: str) -> None:
    """A speed-up axis: log scale, fixed ticks, the line of no change."""
    ax.axvline(1.0, color="black", lw=0.8, ls="--")
    ax.set_xscale("log")
    ax.xaxis.set_major_locator(matplotlib.ticker.FixedLocator(TICKS))
    ax.xaxis.set_major_formatter(matplotlib.ticker.FixedFormatter([f"{x:g}" for x in TICKS]))
    ax.xaxis.set_minor_locator(matplotlib.ticker.NullLocator())
    ax.set_xlabel(f"speed-up in {'time' if what == 'time' else 'games'} to convergence\n"
                  "(median plain / median variant, 95 % CI)")


def draw_speedup(table: pd.DataFrame, out: Path, name: str = "speedup",
                 title: str | None = None) -> list[Path]:
    """Speed-up factors (time, games) with 95 % intervals, per cell and variant."""
    setup()
    fig, axes = plt.subplots(1, 2, figsize=(10, 4.2), sharey=True)
    others = [e for e in dict.fromkeys(table.experiment) if e != PLAIN]
    keys = list(dict.fromkeys(zip(table.game, table.condition, strict=True)))
    for ax, what in zip(axes, ("time", "games"), strict=True):
        for i, (game, cond) in enumerate(keys):
            for j, exp in enumerate(others):
                r = table[(table.game == game) & (table.condition == cond)
                          & (table.experiment == exp)]
                if r.empty or f"speedup_{what}" not in r:
                    continue
                r = r.iloc[0]
                y = i + (j - (len(others) - 1) / 2) * 0.16
                lo, hi = r[f"speedup_{what}_low"], r[f"speedup_{what}_high"]
                if np.isfinite(lo) and np.isfinite(hi):
                    ax.plot([lo, hi], [y, y], color=_colour(exp), lw=1.6)
                ax.plot(r[f"speedup_{what}"], y, "o", color=_colour(exp), ms=5,
                        label=label(exp) if i == 0 else None)
        _log_axis(ax, what)
        ax.set_yticks(range(len(keys)), [f"{g}, {c}" for g, c in keys])
    axes[0].invert_yaxis()  # shared: the first cell on top in both panels
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=max(1, len(labels)), fontsize=8,
               bbox_to_anchor=(0.5, -0.04))
    if title:
        fig.suptitle(title, fontsize=10)
    fig.tight_layout(rect=(0, 0.05, 1, 1))
    return save(fig, out, name)


MARKERS = ("o", "s", "^", "D", "v")


def draw_speedup_by_swarm(tables: dict[Swarm, pd.DataFrame], out: Path,
                          name: str = "speedup_by_n") -> list[Path]:
    """The speed-ups of every swarm side by side: one row per cell and variant run in
    more than one swarm, a marker per swarm."""
    setup()
    counts: dict[str, int] = {}
    for table in tables.values():
        for exp in set(table.experiment) - {PLAIN}:
            counts[exp] = counts.get(exp, 0) + 1
    shared = [e for e in ORDER if counts.get(e, 0) > 1]
    shared += sorted(e for e in counts if counts[e] > 1 and e not in ORDER)
    keys = list(dict.fromkeys(
        (g, c, e) for table in tables.values()
        for g, c, e in zip(table.game, table.condition, table.experiment, strict=True)
        if e in shared))
    keys.sort(key=lambda k: (k[0], k[1] != "strong", k[1], shared.index(k[2])))
    fig, axes = plt.subplots(1, 2, figsize=(10, 1.6 + 0.42 * max(len(keys), 1)), sharey=True)
    n = len(tables)
    for ax, what in zip(axes, ("time", "games"), strict=True):
        for k, table in enumerate(tables.values()):
            for i, (game, cond, exp) in enumerate(keys):
                r = table[(table.game == game) & (table.condition == cond)
                          & (table.experiment == exp)]
                if r.empty or f"speedup_{what}" not in r or pd.isna(r.iloc[0][f"speedup_{what}"]):
                    continue
                r = r.iloc[0]
                y = i + (k - (n - 1) / 2) * 0.3
                lo, hi = r[f"speedup_{what}_low"], r[f"speedup_{what}_high"]
                if np.isfinite(lo) and np.isfinite(hi):
                    ax.plot([lo, hi], [y, y], color=_colour(exp), lw=1.4)
                ax.plot(r[f"speedup_{what}"], y, MARKERS[k % len(MARKERS)], color=_colour(exp),
                        mfc="white" if k else _colour(exp), ms=5)
        _log_axis(ax, what)
        ax.set_yticks(range(len(keys)), [f"{g}, {c}: {label(e)}" for g, c, e in keys])
    axes[0].set_ylim(len(keys) - 0.5, -0.5)  # shared, the first row on top
    handles = [matplotlib.lines.Line2D([], [], marker=MARKERS[k % len(MARKERS)], ls="none",
                                       color="black", mfc="white" if k else "black",
                                       label=swarm.title)
               for k, swarm in enumerate(tables)]
    fig.legend(handles=handles, loc="lower center", ncol=len(handles), fontsize=8,
               bbox_to_anchor=(0.5, -0.02))
    fig.tight_layout(rect=(0, 0.06, 1, 1))
    return save(fig, out, name)


def _grid(n: int, width: float, height: float):
    """A figure with ``n`` panels, two per row; unused panels removed."""
    rows = (n + 1) // 2
    cols = min(n, 2)
    fig, axes = plt.subplots(rows, cols, figsize=(width * cols, height * rows), sharey=True,
                             squeeze=False)
    flat = list(axes.ravel())
    for ax in flat[n:]:
        ax.remove()
    return fig, flat[:n]


def draw_convergence(runs: pd.DataFrame, out: Path, name: str = "convergence",
                     title: str | None = None) -> list[Path]:
    """Fraction of runs converged by time t (censored runs never count), per cell."""
    setup()
    keys = cells(runs)
    fig, axes = _grid(len(keys), 4.2, 3.2)
    for ax, (game, p_sigma) in zip(axes, keys, strict=True):
        for exp in variants(runs):
            sel = runs[(runs.game == game) & (runs.p_sigma == p_sigma)
                       & (runs.experiment == exp)]
            if sel.empty:
                continue
            t = np.sort(sel.time.to_numpy())
            t = t[np.isfinite(t)]
            frac = np.arange(1, len(t) + 1) / len(sel)
            ax.step(np.concatenate([[0.0], t, [sel.t_max.max()]]),
                    np.concatenate([[0.0], frac, [frac[-1] if len(frac) else 0.0]]),
                    where="post", color=_colour(exp), lw=1.3, label=label(exp))
        ax.set_title(f"{game}, {condition_name(p_sigma)}")
        ax.set_xlabel("t (s)")
        ax.set_ylabel("runs converged")
    if runs.converged.all():  # no censored run: the axis ends after the last convergence
        for ax in axes:
            ax.set_xlim(0.0, 1.05 * float(runs.time.max()))
    axes[-1].legend(fontsize=7, loc="lower right")
    if title:
        fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    return save(fig, out, name)


def draw_classes(table: pd.DataFrame, out: Path, name: str = "classes",
                 title: str | None = None) -> list[Path]:
    """Class shares with 95 % intervals, per cell (rows of ``class_table``) and variant."""
    setup()
    keys = list(dict.fromkeys(zip(table.game, table.condition, strict=True)))
    exps = list(dict.fromkeys(table.experiment))
    fig, axes = _grid(len(keys), 4.6, 3.2)
    width = 0.8 / len(exps)
    for ax, (game, cond) in zip(axes, keys, strict=True):
        for j, exp in enumerate(exps):
            r = table[(table.game == game) & (table.condition == cond)
                      & (table.experiment == exp)]
            if r.empty:
                continue
            r = r.iloc[0]
            x = np.arange(4) + (j - (len(exps) - 1) / 2) * width
            h = np.array([r[c] for c in ("OO", "OX", "XO", "XX")]) * 100
            lo = np.array([r[f"{c}_low"] for c in ("OO", "OX", "XO", "XX")]) * 100
            hi = np.array([r[f"{c}_high"] for c in ("OO", "OX", "XO", "XX")]) * 100
            ax.bar(x, h, width, color=_colour(exp), label=label(exp))
            ax.errorbar(x, h, yerr=[h - lo, hi - h], fmt="none", ecolor="black", lw=0.7)
        ax.set_xticks(range(4), list(CLASS_COLOURS))
        ax.set_title(f"{game}, {cond}")
        ax.set_ylabel("share of classified runs (%)")
    axes[-1].legend(fontsize=7)
    if title:
        fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    return save(fig, out, name)


# ---------------------------------------------------------------------------------------
# the page
# ---------------------------------------------------------------------------------------
def _f(x: float, digits: int = 2) -> str:
    return "" if x is None or (isinstance(x, float) and np.isnan(x)) else f"{x:.{digits}f}"


def _num(x: float, digits: int, scale: float = 1.0) -> str:
    if not np.isfinite(x):
        return "inf" if x > 0 else "-inf"
    return f"{round(x * scale, digits) + 0.0:.{digits}f}"  # + 0.0: no '-0'


def _ci(r: pd.Series, name: str, digits: int = 2, scale: float = 1.0) -> str:
    v, lo, hi = r.get(name), r.get(f"{name}_low"), r.get(f"{name}_high")
    if v is None or pd.isna(v):
        return ""
    if not np.isfinite(v):
        return "undefined (median censored)"
    inner = ("interval undefined" if lo is None or pd.isna(lo)
             else f"{_num(lo, digits, scale)} to {_num(hi, digits, scale)}")
    return f"{_num(v, digits, scale)} ({inner})"


def _median_text(v: float, t_max: float, digits: int = 0) -> str:
    return f"> {t_max:g} s (censored)" if not np.isfinite(v) else f"{v:.{digits}f}"


def _games_text(v: float) -> str:
    return "censored" if not np.isfinite(v) else f"{v:.0f}"


def _table(header: list[str], rows: list[list[str]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(lines)


@dataclass
class SwarmResult:
    """The runs of one swarm and the tables computed from them."""

    swarm: Swarm
    runs: pd.DataFrame
    conv: pd.DataFrame
    classes: pd.DataFrame
    pooled: pd.DataFrame


def analyse(runs: pd.DataFrame) -> list[SwarmResult]:
    """The tables of every swarm; each has its own bootstrap generator seeded with
    ``SEED``, so a swarm's numbers do not depend on the other swarms in the database."""
    out = []
    for swarm in swarms(runs):
        sub = swarm.of(runs)
        out.append(SwarmResult(swarm, sub, convergence_table(sub), class_table(sub),
                               class_table(sub, pooled=True)))
    return out


def _seed_text(runs: pd.DataFrame) -> str:
    seeds = sorted(runs.seed.unique())
    sets = {frozenset(g.seed) for _, g in runs.groupby(["experiment", "game", "p_sigma"])}
    same = ("the same seeds for every variant" if len(sets) == 1
            else "not every variant and condition ran every seed: pairs use the seeds both ran")
    return f"{len(seeds)} seeds ({min(seeds)} to {max(seeds)}, {same})"


def _setup_lines(result: SwarmResult) -> list[str]:
    runs, swarm = result.runs, result.swarm
    first = runs.iloc[0]
    world = run_world(first)
    knobs = (f"P_s = {first.p_s:g}, P_rho = {first.p_rho:g}, runs stopped at convergence "
             f"or t_max = {first.t_max:g} s")
    if swarm.arena_scale == "none":
        where = (f"N = {int(first.n_robots)} robots, areas of radius {first.area_radius:g} m, "
                 f"sources {first.source_distance:g} m from the nest (the paper's arena), ")
    else:
        where = (f"N = {int(first.n_robots)} robots on the scaled arena (`arena_scale: "
                 f"{swarm.arena_scale}`, docs/model.md §1.1, k = sqrt(N / {PAPER_N}) = "
                 f"{world.factor:.3g}): nest and sources of radius {world.area_radius:.3g} m, "
                 f"sources {world.source_distance:.3g} m from the nest, start square of side "
                 f"{world.start_square:.3g} m, ")
    lines = [
        f"- {len(runs)} runs: {len(variants(runs))} variants x {len(cells(runs))} conditions "
        f"x {_seed_text(runs)}.",
        f"- {where}{knobs}.",
        f"- Engine fingerprint(s): {', '.join(sorted(runs.code_version.dropna().unique()))}; "
        f"simulation wall time summed over runs: {runs.wall_s.sum():.0f} s.",
        "",
        "| variant | options (from the runs' configuration) |",
        "|---|---|",
    ]
    for exp in variants(runs):
        lines.append(f"| {label(exp)} | {describe(runs[runs.experiment == exp].iloc[0])} |")
    return lines


CONVERGENCE_TEXT = (
    "Median time and games to convergence (games: played games, ignored ones included); a "
    "run not converged by t_max is censored. Speed-up: median of the plain game / median "
    f"of the variant, 95 % paired-bootstrap interval ({BOOTSTRAP} resamples of seeds); "
    "above 1 the variant is faster. 'first' counts the seeds in which the variant "
    "converged before the plain game, against those in which it converged after (sign "
    "test p).")
CLASSES_TEXT = (
    "Shares (%) of the classified runs (docs/model.md §7.5) with 95 % bootstrap intervals. "
    "First O = OO + OX (the final word names the selected source: matching), complete = "
    "OX + XO (one word of each source).")
POOLED_TEXT = (
    "Pooled over both conditions (seeds resampled within each condition), with the change "
    "from the plain game in percentage points (paired by seed, 95 % interval):")


def _conv_rows(conv: pd.DataFrame) -> str:
    header = ["game", "condition", "variant", "converged", "median t (s)", "median games",
              "speed-up in time", "speed-up in games", "first in time (p)",
              "ignored games per run"]
    rows = []
    for _, r in conv.iterrows():
        plain = r.experiment == PLAIN or pd.isna(r.get("faster_time"))
        first_col = "" if plain else (
            f"{int(r.faster_time)} vs {int(r.slower_time)} (p = {r.sign_p_time:.2g})")
        rows.append([r.game, r.condition, label(r.experiment),
                     f"{int(r.converged)} / {int(r.runs)}",
                     _median_text(r.median_time, r.t_max),
                     _games_text(r.median_games),
                     "" if plain else _ci(r, "speedup_time"),
                     "" if plain else _ci(r, "speedup_games"),
                     first_col, _f(r.ignored_per_run, 1)])
    return _table(header, rows)


def _swarm_lines(result: SwarmResult, rel: Path, level: str) -> list[str]:
    """Setup, convergence and classes of one swarm; ``level`` the headings' ``#``s."""
    sfx = result.swarm.suffix
    lines = [f"{level} Setup", "", *_setup_lines(result), "",
             f"{level} Convergence", "", CONVERGENCE_TEXT, "", _conv_rows(result.conv), "",
             f"![speed-up factors]({rel / f'speedup{sfx}.png'})", "",
             f"![runs converged over time]({rel / f'convergence{sfx}.png'})", "",
             f"{level} Classes of the last two words", "", CLASSES_TEXT, ""]
    lines += _class_rows(result.classes)
    lines += ["", f"![class shares]({rel / f'classes{sfx}.png'})", ""]
    if (result.runs.groupby("game").p_sigma.nunique() > 1).any():
        lines += [POOLED_TEXT, ""]
        lines += _class_rows(result.pooled, differences=True)
        lines.append("")
    return lines


def _verdicts(conv: pd.DataFrame, exp: str, what: str) -> str:
    """How many cells have the speed-up's interval above 1, around 1, below 1."""
    sel = conv[conv.experiment == exp]
    low, high = sel[f"speedup_{what}_low"], sel[f"speedup_{what}_high"]
    above, below = int((low > 1).sum()), int((high < 1).sum())
    undefined = int((low.isna() | high.isna()).sum())
    text = f"{above} / {len(sel) - above - below - undefined} / {below}"
    return text + (f" ({undefined} undefined)" if undefined else "")


def _comparison_lines(results: list[SwarmResult], rel: Path) -> list[str]:
    lines = ["## The speed-up against the swarm", "",
             "Cells (game and condition) in which the 95 % interval of a variant's speed-up "
             "lies above 1 (faster than the plain game), contains 1, or lies below 1 "
             "(slower), in each swarm; the figure shows every factor side by side (filled "
             "marker: the first swarm of the legend).", "",
             f"![speed-up factors of every swarm]({rel / 'speedup_by_n.png'})", ""]
    header = ["variant", "swarm", "cells", "seeds per cell",
              "time: above / contains / below 1", "games: above / contains / below 1"]
    rows = []
    everywhere = [e for e in variants(pd.concat([r.runs for r in results]))
                  if e != PLAIN and sum(e in set(r.conv.experiment) for r in results) > 1]
    for exp in everywhere:
        for r in results:
            if exp not in set(r.conv.experiment):
                continue
            per_cell = r.runs[r.runs.experiment == exp].groupby(["game", "p_sigma"]).size()
            seeds = (f"{per_cell.min()}" if per_cell.min() == per_cell.max()
                     else f"{per_cell.min()} to {per_cell.max()}")
            rows.append([label(exp), r.swarm.title, str(len(per_cell)), seeds,
                         _verdicts(r.conv, exp, "time"), _verdicts(r.conv, exp, "games")])
    return [*lines, _table(header, rows), ""]


def _spread(conv: pd.DataFrame) -> float:
    """The median ratio of upper to lower interval end over a swarm's speed-ups (time
    and games, every variant and cell); NaN without a finite one."""
    ratios = []
    for what in ("time", "games"):
        if f"speedup_{what}_low" in conv:
            with np.errstate(divide="ignore", invalid="ignore"):
                ratios += list(conv[f"speedup_{what}_high"] / conv[f"speedup_{what}_low"])
    finite = [x for x in ratios if np.isfinite(x)]
    return float(np.median(finite)) if finite else float("nan")


def _not_measured_lines(results: list[SwarmResult]) -> list[str]:
    lines = ["## Not measured here", ""]
    reference = next((r for r in results if r.swarm.paper), results[0])
    ref_variants = variants(reference.runs)
    ref_cells = cells(reference.runs)
    ref_seeds = reference.runs.groupby(["experiment", "game", "p_sigma"]).size().min()
    items = []
    scaled = [r for r in results if r is not reference]
    for r in scaled:
        name = r.swarm.title
        missing = [label(e) for e in ref_variants if e not in set(r.runs.experiment)]
        if missing:
            items.append(f"{name}: the variants {', '.join(missing)} (run at "
                         f"{reference.swarm.title} only).")
        lost = [f"{g}, {condition_name(p)}" for g, p in ref_cells if (g, p) not in cells(r.runs)]
        if lost:
            items.append(f"{name}: the conditions {'; '.join(lost)}.")
        seeds = r.runs.groupby(["experiment", "game", "p_sigma"]).size().min()
        if seeds < ref_seeds:
            width, ref_width = _spread(r.conv), _spread(reference.conv)
            text = (f"{name} has {seeds} seeds per variant and condition against "
                    f"{ref_seeds} at {reference.swarm.title}")
            if np.isfinite(width) and np.isfinite(ref_width) and ref_width > 1:
                scale = np.log(width) / np.log(ref_width)  # of the widths on the log axis
                how = ("narrower" if scale < 0.9 else "wider" if scale > 1.1
                       else "about as wide")
                text += (f"; its speed-up intervals are nonetheless {how} (median ratio of "
                         f"upper to lower end over its variants and cells {width:.2f} "
                         f"against {ref_width:.2f})"
                         if how != "wider" else
                         f", and its speed-up intervals are wider (median ratio of upper to "
                         f"lower end {width:.2f} against {ref_width:.2f})")
            items.append(text + ".")
        world = run_world(r.runs.iloc[0])
        if r.swarm.arena_scale != "none":
            items.append(
                f"{name}: the swarm's size and the arena's geometry change together "
                f"(areas of radius {world.area_radius:.3g} m, sources "
                f"{world.source_distance:.3g} m from the nest; docs/model.md §1.1), so "
                f"what in a difference from N = {reference.swarm.n_robots} comes from the number "
                "of robots and what from the geometry is not separated.")
    if not any(r.swarm.arena_scale == "density" for r in results):
        items.append("N = 1000 on the scaled arena: no runs in this database (`make "
                     "beyond-language-scaled` adds them).")
    sizes = [str(n) for n in dict.fromkeys(r.swarm.n_robots for r in results)]
    sizes_text = sizes[0] if len(sizes) == 1 else ", ".join(sizes[:-1]) + " and " + sizes[-1]
    items.append(f"Swarm sizes other than N = {sizes_text}, other option values (speaker exponent, "
                 "decay rate, quorum threshold and window), the category game and "
                 "environments that change (docs/model.md §16) are not measured with these "
                 "variants.")
    return lines + [f"- {item}" for item in items] + [""]


def page(results: list[SwarmResult], figures: Path, page_path: Path, db: Path) -> str:
    """The markdown page, every number from the tables of ``results``."""
    rel = Path(os.path.relpath(figures, page_path.parent))
    lines = [
        "# Results beyond the paper: frequency-biased speaking and quorum sensing",
        "",
        "Generated by `make beyond-language` (N = 50 on the paper's arena, "
        "`configs/beyond/*.yaml`) and `make beyond-language-scaled` (N = 1000 on the scaled "
        "arena, `configs/beyond/scaled/*.yaml`), both through `analysis/beyond.py`, from "
        f"`{_shown(db)}`; do not edit by hand. The rules are docs/model.md §15; the "
        "statistics are described in the module's docstring and in docs/model.md §15.3. "
        "Each swarm's variants are compared with the plain game of the same swarm and "
        "seeds.",
        "",
    ]
    for i, result in enumerate(results):
        if i == 0 and result.swarm.paper:
            lines += _swarm_lines(result, rel, "##")
        else:
            lines += [f"## {result.swarm.title}", ""]
            lines += _swarm_lines(result, rel, "###")
    if len(results) > 1:
        lines += _comparison_lines(results, rel)
    lines += _not_measured_lines(results)
    return "\n".join(lines)


def _class_rows(table: pd.DataFrame, differences: bool = False) -> list[str]:
    names = ("OO", "OX", "XO", "XX", "first_O", "complete")
    header = ["game", "condition", "variant", "classified", "OO %", "OX %", "XO %", "XX %",
              "first O %", "complete %"]
    rows = []
    for _, r in table.iterrows():
        cells_ = [r.game, r.condition, label(r.experiment), str(int(r.classified))]
        cells_ += [_ci(r, n, 0, 100) for n in names]
        rows.append(cells_)
        if differences and r.experiment != PLAIN and "d_OO" in r and not pd.isna(r.get("d_OO")):
            rows.append(["", "", "change from plain", ""]
                        + [_ci(r, f"d_{n}", 0, 100) for n in names])
    return [_table(header, rows)]


def write(db: Path = DB, figures: Path = FIGURES, page_path: Path = PAGE) -> list[Path]:
    """Read ``db``, draw the figures into ``figures`` and write ``page_path``."""
    with Store(db, read_only=True) as store:
        runs = load(store)
    if runs.empty:
        raise SystemExit(f"{db}: no runs of the beyond experiments")
    figures.mkdir(parents=True, exist_ok=True)
    results = analyse(runs)
    written: list[Path] = []
    for r in results:
        sfx, title = r.swarm.suffix, (None if r.swarm.paper else r.swarm.title)
        written += draw_speedup(r.conv, figures, f"speedup{sfx}", title)
        written += draw_convergence(r.runs, figures, f"convergence{sfx}", title)
        written += draw_classes(r.classes, figures, f"classes{sfx}", title)
    if len(results) > 1:
        written += draw_speedup_by_swarm({r.swarm: r.conv for r in results}, figures)
    page_path.write_text(page(results, figures, page_path, db))
    return [*written, page_path]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m analysis.beyond",
                                     description=__doc__.splitlines()[0])
    parser.add_argument("db", nargs="?", type=Path, default=DB)
    parser.add_argument("--figures", type=Path, default=FIGURES)
    parser.add_argument("--page", type=Path, default=PAGE)
    args = parser.parse_args(argv)
    for path in write(args.db, args.figures, args.page):
        print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
