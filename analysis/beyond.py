"""Beyond the paper: frequency-biased speaking and quorum sensing against the plain
minimal naming game (docs/model.md §15.3). ``make beyond-language`` runs
``configs/beyond/*.yaml`` and then this module, which reads the database and writes the
figures and ``docs/results_beyond.md``. Every number of that page is computed here from
the database; none is typed.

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
import sys
from dataclasses import dataclass
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import matplotlib.ticker  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
from scipy import stats  # noqa: E402

from abm.store import Store  # noqa: E402
from analysis.figures.style import CLASS_COLOURS, condition_name, save, setup  # noqa: E402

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
       r.area_radius, r.source_distance, r.t_max, r.wall_s, r.code_version,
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


def load(store: Store) -> pd.DataFrame:
    """One row per run of the beyond experiments, with its games and censored times."""
    runs = store.query(RUNS_SQL)
    converged = runs.converged.fillna(False).astype(bool)
    runs["converged"] = converged
    runs["time"] = runs.t_conv.where(converged, np.inf).astype(float)
    runs["games_to_conv"] = runs.games.astype(float).where(converged, np.inf)
    runs["condition"] = runs.p_sigma.map(condition_name)
    return runs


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


def draw_speedup(table: pd.DataFrame, out: Path) -> list[Path]:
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
        ax.axvline(1.0, color="black", lw=0.8, ls="--")
        ax.set_xscale("log")
        ax.xaxis.set_major_locator(matplotlib.ticker.FixedLocator(TICKS))
        ax.xaxis.set_major_formatter(matplotlib.ticker.FixedFormatter([f"{x:g}" for x in TICKS]))
        ax.xaxis.set_minor_locator(matplotlib.ticker.NullLocator())
        ax.set_xlabel(f"speed-up in {'time' if what == 'time' else 'games'} to convergence\n"
                      "(median plain / median variant, 95 % CI)")
        ax.set_yticks(range(len(keys)), [f"{g}, {c}" for g, c in keys])
    axes[0].invert_yaxis()  # shared: the first cell on top in both panels
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=max(1, len(labels)), fontsize=8,
               bbox_to_anchor=(0.5, -0.04))
    fig.tight_layout(rect=(0, 0.05, 1, 1))
    return save(fig, out, "speedup")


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


def draw_convergence(runs: pd.DataFrame, out: Path) -> list[Path]:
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
    axes[-1].legend(fontsize=7, loc="lower right")
    fig.tight_layout()
    return save(fig, out, "convergence")


def draw_classes(table: pd.DataFrame, out: Path) -> list[Path]:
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
    fig.tight_layout()
    return save(fig, out, "classes")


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


def page(runs: pd.DataFrame, conv: pd.DataFrame, classes: pd.DataFrame,
         pooled: pd.DataFrame, figures: Path, page_path: Path, db: Path) -> str:
    """The markdown page, every number from the tables above."""
    rel = Path(os.path.relpath(figures, page_path.parent))
    first = runs.iloc[0]
    seeds = sorted(runs.seed.unique())
    lines = [
        "# Results beyond the paper: frequency-biased speaking and quorum sensing",
        "",
        "Generated by `make beyond-language` (`analysis/beyond.py`) from "
        f"`{_shown(db)}`; do not "
        "edit by hand. The rules are docs/model.md §15; the statistics are described in "
        "the module's docstring and in docs/model.md §15.3.",
        "",
        "## Setup",
        "",
        f"- {len(runs)} runs: {len(variants(runs))} variants x "
        f"{len(cells(runs))} conditions x {len(seeds)} seeds "
        f"({min(seeds)} to {max(seeds)}, the same seeds for every variant).",
        f"- N = {int(first.n_robots)} robots, areas of radius {first.area_radius:g} m, "
        f"sources {first.source_distance:g} m from the nest (the paper's arena), "
        f"P_s = {first.p_s:g}, P_rho = {first.p_rho:g}, runs stopped at convergence or "
        f"t_max = {first.t_max:g} s.",
        f"- Engine fingerprint(s): {', '.join(sorted(runs.code_version.dropna().unique()))}; "
        f"simulation wall time summed over runs: {runs.wall_s.sum():.0f} s.",
        "",
        "| variant | options (from the runs' configuration) |",
        "|---|---|",
    ]
    for exp in variants(runs):
        lines.append(f"| {label(exp)} | {describe(runs[runs.experiment == exp].iloc[0])} |")
    lines += ["", "## Convergence", "",
              "Median time and games to convergence (games: played games, ignored ones "
              "included); a run not converged by t_max is censored. Speed-up: median of the "
              "plain game / median of the variant, 95 % paired-bootstrap interval "
              f"({BOOTSTRAP} resamples of seeds); above 1 the variant is faster. "
              "'first' counts the seeds in which the variant converged before the plain "
              "game, against those in which it converged after (sign test p).", ""]
    header = ["game", "condition", "variant", "converged", "median t (s)", "median games",
              "speed-up in time", "speed-up in games", "first in time (p)",
              "ignored games per run"]
    rows = []
    for _, r in conv.iterrows():
        first_col = "" if r.experiment == PLAIN else (
            f"{int(r.faster_time)} vs {int(r.slower_time)} (p = {r.sign_p_time:.2g})")
        rows.append([r.game, r.condition, label(r.experiment),
                     f"{int(r.converged)} / {int(r.runs)}",
                     _median_text(r.median_time, r.t_max),
                     _games_text(r.median_games),
                     "" if r.experiment == PLAIN else _ci(r, "speedup_time"),
                     "" if r.experiment == PLAIN else _ci(r, "speedup_games"),
                     first_col, _f(r.ignored_per_run, 1)])
    lines += [_table(header, rows), "",
              f"![speed-up factors]({rel / 'speedup.png'})", "",
              f"![runs converged over time]({rel / 'convergence.png'})", ""]
    lines += ["## Classes of the last two words", "",
              "Shares (%) of the classified runs (docs/model.md §7.5) with 95 % bootstrap "
              "intervals. First O = OO + OX (the final word names the selected source: "
              "matching), complete = OX + XO (one word of each source).", ""]
    lines += _class_rows(classes)
    lines += ["", f"![class shares]({rel / 'classes.png'})", "",
              "Pooled over both conditions (seeds resampled within each condition), with "
              "the change from the plain game in percentage points (paired by seed, 95 % "
              "interval):", ""]
    lines += _class_rows(pooled, differences=True)
    lines += ["", "## Not measured here", "",
              "N = 1000 on a scaled arena: it needs the arena scaling that is being added "
              "elsewhere in the project (several sources, depletion); the experiment files "
              "of `configs/beyond/` with `n_robots` and the scaled arena's keys will serve "
              "once it exists.", ""]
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
    conv = convergence_table(runs)
    classes = class_table(runs)
    pooled = class_table(runs, pooled=True)
    written = draw_speedup(conv, figures) + draw_convergence(runs, figures)
    written += draw_classes(classes, figures)
    page_path.write_text(page(runs, conv, classes, pooled, figures, page_path, db))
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
