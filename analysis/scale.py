"""``make scale-study``: the naming games against N on the scaled arena -> docs/results_scale.md.

Reads the runs of the ``scale_naming_n*`` experiments (configs/scale/) from a database
and writes a generated markdown section with its figure: convergence time and games to
convergence against N with fitted exponents beside the mean-field naming game's, the
class distribution of the last two words (OO/OX/XO/XX) against N, where the robots are
(shares of the swarm and robots per square metre in the nest and in the sources, from
the snapshots), and a short reading; then the same on the similar arena
(``scale_similar_n*``, ``arena_scale: similar``), where the crowding stays the paper's,
with how long contacts last there (``scale_contacts_similar``). Every estimate has its 95 %
interval: Kaplan-Meier medians, exponents from a Weibull accelerated-failure-time model,
Clopper-Pearson class shares, Newcombe differences with Holm-adjusted p-values. Unconverged
runs are censored at t_max: they enter the medians and the exponents as censored, while
the class shares and hearing rates are over converged runs (the tables count both).
The page opens with its findings in short, which docs/results.md carries too.
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import pandas as pd

if TYPE_CHECKING:
    from analysis.stats import Interval

# the study's runs: the scaled arena's experiments and the similar arena's
SCALE_RUNS = ("(r.experiment LIKE 'scale_naming_n%' OR r.experiment LIKE 'scale_similar_n%') "
              "AND r.status = 'ok'")
RUNS_SQL = f"""
SELECT r.run_id, r.n_robots, r.game, r.seed, r.converged, r.t_conv, r.t_end, r.t_max,
       r.t_warmup, r.w_oo, r.w_ox, r.w_xo, r.w_xx, r.wall_s, r.n_words_created,
       coalesce(g.games, 0) AS games, coalesce(r.arena_scale, 'none') AS arena_scale
FROM runs r
LEFT JOIN (SELECT run_id, count(*) AS games FROM games GROUP BY run_id) g USING (run_id)
WHERE {SCALE_RUNS}
ORDER BY r.n_robots, r.game, r.seed
"""
MEAN_FIELD_GAMES = 1.5  # minimal naming game, complete graph: t_conv ~ N^1.5 games
# where the robots are: each run's mean over its snapshots from the end of warm-up on
OCCUPANCY_SQL = f"""
SELECT r.run_id, r.n_robots, r.game, r.config_json, coalesce(r.arena_scale, 'none')
       AS arena_scale, count(*) AS snapshots,
       avg(s.n_in_nest) AS in_nest, avg(s.n_in_sources) AS in_sources
FROM runs r JOIN snapshots s USING (run_id)
WHERE {SCALE_RUNS} AND s.t >= r.t_warmup
GROUP BY ALL
ORDER BY r.n_robots, r.game, r.run_id
"""


# contacts on the similar arena (configs/scale/contacts_similar.yaml): per run, the
# contacts that start after warm-up and end before the run does (one still going at the
# end has no known duration)
CONTACTS_SQL = """
SELECT r.run_id, r.n_robots, r.config_json, r.t_warmup, r.t_end, count(c.t_start) AS contacts,
       coalesce(sum(c.t_end - c.t_start), 0) AS time_in_contact,
       avg(c.t_end - c.t_start) AS mean_duration
FROM runs r LEFT JOIN contacts c
  ON c.run_id = r.run_id AND c.t_start >= r.t_warmup AND c.t_end < r.t_end
WHERE r.experiment = 'scale_contacts_similar' AND r.status = 'ok'
GROUP BY ALL
ORDER BY r.n_robots, r.run_id
"""


def _iv(r, column: str) -> Interval:
    """A summary row's estimate of ``column`` with its interval (``<column>_lo``, ``_hi``)."""
    from analysis.stats import Interval

    return Interval(getattr(r, column), getattr(r, f"{column}_lo"), getattr(r, f"{column}_hi"),
                    r.runs)


def _fmt(r, column: str, digits: int = 2) -> str:
    """'0.25 [0.21, 0.29]': ``_iv`` formatted."""
    from analysis.stats import fmt_value

    return fmt_value(_iv(r, column), digits)


def _means(g: pd.DataFrame, columns) -> dict[str, float]:
    """The mean over the rows of ``g`` of each column, with its 95 % Student-t interval."""
    from analysis import stats

    row = {}
    for column in columns:
        iv = stats.mean(g[column])
        row.update({column: iv.estimate, f"{column}_lo": iv.lo, f"{column}_hi": iv.hi})
    return row


def load_runs(db: Path) -> pd.DataFrame:
    from abm.store import Store

    with Store(db, read_only=True) as store:
        return store.query(RUNS_SQL)


def load_occupancy(db: Path) -> pd.DataFrame:
    """Per run: the mean number of robots in the nest and in the sources after warm-up,
    as shares of the swarm and as robots per square metre of the run's own areas."""
    from abm.config import make_config
    from abm.motion import Arena
    from abm.store import Store

    with Store(db, read_only=True) as store:
        occ = store.query(OCCUPANCY_SQL)
    nest_m2, sources_m2 = [], []
    for text in occ.config_json:
        arena = Arena.from_config(make_config(json.loads(text)))
        area = math.pi * arena.radii**2
        nest_m2.append(float(area[0]))
        sources_m2.append(float(area[1:][arena.present[1:]].sum()))
    n = occ.n_robots.astype(float)
    in_nest, in_sources = occ.in_nest.astype(float), occ.in_sources.astype(float)
    return occ.drop(columns="config_json").assign(
        share_nest=in_nest / n, share_sources=in_sources / n,
        share_between=(n - in_nest - in_sources) / n,
        density_nest=in_nest / np.array(nest_m2), density_sources=in_sources / np.array(sources_m2))


def load_contacts(db: Path) -> pd.DataFrame:
    """Per run of the contacts experiment: the world's factor k, contacts per robot and
    second (each contact counts for both robots), their mean duration, that duration
    times k, and the mean number of robots in range of a robot (time in contact per robot
    and second)."""
    from abm.config import make_config, world_geometry
    from abm.store import Store

    with Store(db, read_only=True) as store:  # (sql/schema.sql gives every file the table)
        runs = store.query(CONTACTS_SQL)
    if runs.empty:
        return runs
    k = np.array([world_geometry(make_config(json.loads(t))).factor for t in runs.config_json])
    robot_s = runs.n_robots.astype(float) * (runs.t_end - runs.t_warmup)
    return runs.drop(columns="config_json").assign(
        k=k, rate=2 * runs.contacts / robot_s, duration_k=runs.mean_duration * k,
        neighbours=2 * runs.time_in_contact / robot_s)


CONTACT_COLUMNS = ("rate", "mean_duration", "duration_k", "neighbours")


def summarise_contacts(contacts: pd.DataFrame) -> pd.DataFrame:
    """One row per N: the mean over runs of each contact column with its 95 % Student-t
    interval (``<column>_lo``, ``<column>_hi``)."""
    return pd.DataFrame([{"n": int(n), "k": float(g.k.iloc[0]), "runs": len(g),
                          "contacts": int(g.contacts.sum()), **_means(g, CONTACT_COLUMNS)}
                         for n, g in contacts.groupby("n_robots")])


def _contacts_section(contacts: pd.DataFrame) -> list[str]:
    """How long a contact lasts on the similar arena against N, and what that changes."""
    if contacts is None or contacts.empty:
        return []
    lines = ["### Contacts", "",
             "From `configs/scale/contacts_similar.yaml` (the spatial game, 2000 s, every "
             "contact recorded): a contact is a time two robots spend within d_I of each "
             "other (`record_contacts`, docs/model.md §8.2); those that start after warm-up "
             "and end before the run are counted. Contacts per robot and second count each "
             "contact for both robots; robots in range is the time in contact per robot and "
             "second (the mean number of others within d_I). Means over runs with 95 % "
             "Student-t intervals.",
             "", "| N | k | runs | contacts | contacts per robot and second | mean duration "
             "(s) | duration times k (s) | robots in range |", "|---|---|---|---|---|---|---|---|"]
    for r in contacts.itertuples():
        lines.append(f"| {r.n} | {r.k:.2f} | {r.runs} | {r.contacts} | {_fmt(r, 'rate', 3)} | "
                     f"{_fmt(r, 'mean_duration')} | {_fmt(r, 'duration_k')} | "
                     f"{_fmt(r, 'neighbours')} |")
    lines.append("")
    if len(contacts) >= 2:
        first, last = contacts.iloc[0], contacts.iloc[-1]
        n0, n1 = int(first.n), int(last.n)
        text = (f"From N = {n0} to N = {n1} (k = {last.k:.2f}) a contact's mean "
                f"duration goes from {first.mean_duration:.2f} s to {last.mean_duration:.2f}"
                f" s (x{last.mean_duration / first.mean_duration:.2f}; 1 / k = "
                f"{1 / last.k:.2f}), a robot's contacts per second from {first.rate:.3f} to "
                f"{last.rate:.3f} (x{last.rate / first.rate:.2f}; k = {last.k:.2f}), and "
                f"the robots in range from {first.neighbours:.2f} to {last.neighbours:.2f}.")
        scaled = abs(last.duration_k / first.duration_k - 1) < 0.1
        if scaled:
            text += (f" Duration times k stays within 10 % of N = {n0}'s (point "
                     "estimates): the similar arena keeps the crowding (how many robots a "
                     "broadcast reaches) and the games a robot hears per second, but its "
                     "robots cross each other's range k times faster, so a pair stays in "
                     "contact for 1 / k of the paper's time and a robot meets about k times "
                     "as many partners per second: the swarm is better mixed than the "
                     "paper's.")
        else:
            text += (f" Duration times k changes by more than 10 % from N = {n0} to "
                     f"N = {n1} (point estimates): contacts do not simply shorten as 1 / k here.")
        lines += [text, ""]
    return lines


OCCUPANCY = ("share_nest", "share_sources", "share_between", "density_nest", "density_sources")


def summarise_occupancy(occ: pd.DataFrame) -> pd.DataFrame:
    """One row per (game, N): the mean over runs of each occupancy column, with its 95 %
    Student-t interval (``<column>_lo``, ``<column>_hi``)."""
    return pd.DataFrame([{"game": game, "n": int(n), "runs": int(g[OCCUPANCY[0]].notna().sum()),
                          **_means(g, OCCUPANCY)}
                         for (game, n), g in occ.groupby(["game", "n_robots"])])


CLASSES = ("oo", "ox", "xo", "xx")


def _times(runs: pd.DataFrame) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per run: time from warm-up to t* (to the run's end where it never converged),
    games played until then, and whether it converged (False: censored at t_end)."""
    done = runs.converged.fillna(False).astype(bool).to_numpy()
    end = np.where(done, runs.t_conv.to_numpy(dtype=float), runs.t_end.to_numpy(dtype=float))
    return end - runs.t_warmup.to_numpy(dtype=float), runs.games.to_numpy(dtype=float), done


def summarise(runs: pd.DataFrame) -> pd.DataFrame:
    """One row per (game, N): counts, censoring, Kaplan-Meier medians of the time and of
    the games to t* (censored runs count up to their end), class shares; each estimate
    with its 95 % interval (``<column>_lo``, ``<column>_hi``)."""
    from analysis import stats

    rows = []
    for (game, n), g in runs.groupby(["game", "n_robots"]):
        conv = g[g.converged.fillna(False).astype(bool)]
        weights = conv[["w_oo", "w_ox", "w_xo", "w_xx"]].astype(float)
        classed = weights.dropna()
        shares = classed.sum() / len(classed) if len(classed) else weights.sum() * math.nan
        durations, games, done = _times(g)
        km_t, km_games = stats.km_median(durations, done), stats.km_median(games, done)
        # games a robot takes part in as hearer, per second of communication
        rate = stats.median(conv.games / (n * (conv.t_conv - conv.t_warmup)))
        row = {
            "game": game, "n": int(n), "runs": len(g), "converged": len(conv),
            "censored": len(g) - len(conv), "t_km": km_t.median.estimate, "t_km_lo": km_t.median.lo,
            "t_km_hi": km_t.median.hi,
            "games_km": km_games.median.estimate, "games_km_lo": km_games.median.lo,
            "games_km_hi": km_games.median.hi,
            "rate_median": rate.estimate, "rate_median_lo": rate.lo, "rate_median_hi": rate.hi,
            "classed": len(classed), "wall_s_mean": float(g.wall_s.mean()),
        }
        for cls in CLASSES:  # Clopper-Pearson over the classed runs (weights may split)
            value = shares.get(f"w_{cls}", math.nan)
            iv = stats.share(value * len(classed), len(classed)) if len(classed) else None
            row.update({cls: value, f"{cls}_lo": iv.lo if iv else math.nan,
                        f"{cls}_hi": iv.hi if iv else math.nan})
        rows.append(row)
    return pd.DataFrame(rows)


def _aft_exponents(g: pd.DataFrame) -> dict:
    from analysis import stats

    durations, games, done = _times(g)
    x = np.log10(g.n_robots.to_numpy(dtype=float))
    x -= x.mean()  # centred, and the times in units of their medians: neither changes the
    # slope, and the fit converges where raw values (log10 N near 3, hundreds of
    # thousands of games) leave it rank-deficient
    t = stats.aft_slope(durations / np.median(durations), done, x)
    k = stats.aft_slope(games / np.median(games), done, x)
    return {"sizes": int(g.n_robots.nunique()), "runs": len(g), "t": t.estimate,
            "t_lo": t.lo, "t_hi": t.hi, "games": k.estimate, "games_lo": k.lo,
            "games_hi": k.hi}


EXPONENT_COLUMNS = ["game", "n_from", "n_to", "sizes", "runs", "t", "t_lo", "t_hi", "games",
                    "games_lo", "games_hi"]


def exponents(runs: pd.DataFrame) -> pd.DataFrame:
    """Per game: the exponents of the time and of the games to t* against N, with 95 %
    intervals, from a Weibull accelerated-failure-time model of every run on log10 N
    (censored runs enter as censored at their end; ``stats.aft_slope``): first over every
    size (``n_from``, ``n_to`` the smallest and largest N), then between each pair of
    consecutive sizes (the local exponents, which one power law would make equal)."""
    rows = []
    for game, g in runs.groupby("game"):
        ns = sorted(g.n_robots.unique())
        if len(ns) < 2:
            continue
        rows.append({"game": game, "n_from": int(ns[0]), "n_to": int(ns[-1]),
                     **_aft_exponents(g)})
        if len(ns) > 2:
            for a, b in zip(ns, ns[1:], strict=False):
                rows.append({"game": game, "n_from": int(a), "n_to": int(b),
                             **_aft_exponents(g[g.n_robots.isin([a, b])])})
    return pd.DataFrame(rows, columns=EXPONENT_COLUMNS)


def _overall(fits: pd.DataFrame) -> pd.DataFrame:
    """The exponent over every size, one row per game."""
    first = fits.groupby("game").n_from.transform("min")
    last = fits.groupby("game").n_to.transform("max")
    return fits[(fits.n_from == first) & (fits.n_to == last)]


def _exponent(fits: pd.DataFrame | None, game: str, column: str) -> str:
    """'N^0.24 [0.18, 0.30]' from ``exponents``, or '' when not fitted."""
    if fits is None or fits.empty:
        return ""
    row = _overall(fits)
    row = row[row.game == game]
    if row.empty or not np.isfinite(row[column].iloc[0]):
        return ""
    r = row.iloc[0]
    return f"N^{r[column]:.2f} [{r[f'{column}_lo']:.2f}, {r[f'{column}_hi']:.2f}]"


def figure(summary: pd.DataFrame, out: Path, occupancy: pd.DataFrame | None = None,
           fits: pd.DataFrame | None = None) -> None:
    """Convergence time, games to convergence (Kaplan-Meier medians with their 95 %
    intervals; the legend gives ``fits``' exponents) and classes against N; with
    ``occupancy`` (``summarise_occupancy``) a fourth panel: robots per square metre in the
    nest and in the sources against N."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    panels = 3 if occupancy is None or occupancy.empty else 4
    fig, axes = plt.subplots(1, panels, figsize=(4.7 * panels, 4))
    for game, g in summary.groupby("game"):
        for ax, column, fit in ((axes[0], "t_km", "t"), (axes[1], "games_km", "games")):
            est = g[column].where(np.isfinite(g[column]))
            err = np.vstack((est - g[f"{column}_lo"], g[f"{column}_hi"] - est))
            err = np.where(np.isfinite(err), err, 0.0)
            ax.errorbar(g.n, est, yerr=err, fmt="o-", capsize=3,
                        label=f"{game}: {_exponent(fits, game, fit)}".rstrip(": "))
    for ax in axes[:2]:
        ax.set(xscale="log", yscale="log")
    ns = np.array(sorted(summary.n.unique()), float)
    finite = summary.games_km.where(np.isfinite(summary.games_km)).dropna()
    if len(ns) and len(finite):
        ref = finite.iloc[0] * (ns / ns[0]) ** MEAN_FIELD_GAMES
        axes[1].loglog(ns, ref, "k:", label="mean field N^1.5")
    axes[0].set(xlabel="robots N", ylabel="t* - t_warmup (s), Kaplan-Meier median, 95 % CI",
                title="convergence time")
    axes[1].set(xlabel="robots N", ylabel="games until t*, Kaplan-Meier median, 95 % CI",
                title="games to convergence")
    width = 0.38
    colours = {"oo": "#1b9e77", "ox": "#7570b3", "xo": "#e7298a", "xx": "#d95f02"}
    position = {n: i for i, n in enumerate(ns)}
    for k, (game, g) in enumerate(summary.groupby("game")):
        x = np.array([position[float(n)] for n in g.n]) + (k - 0.5) * width
        bottom = np.zeros(len(g))
        for cls, colour in colours.items():
            vals = g[cls].fillna(0).to_numpy()
            axes[2].bar(x, vals, width, bottom=bottom, color=colour,
                        label=cls.upper() if k == 0 else None,
                        edgecolor="black" if game == "spatial" else None)
            bottom += vals
        for xi in x:
            axes[2].text(xi, 0.02, game[0], ha="center", fontsize=8, color="white")
    axes[2].set_xticks(np.arange(len(ns)), [str(int(n)) for n in ns])
    axes[2].set(xlabel="robots N (c: classic, s: spatial, outlined)",
                ylabel="share of classed runs", title="class of the last two words")
    for ax in axes[:2]:
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
    axes[2].legend(fontsize=8, loc="lower right")
    if panels == 4:
        ax = axes[3]
        for (game, g), marker in zip(occupancy.groupby("game"), "os", strict=False):
            for column, colour, where in (("density_nest", "C0", "nest"),
                                          ("density_sources", "C2", "sources")):
                err = np.vstack((g[column] - g[f"{column}_lo"], g[f"{column}_hi"] - g[column]))
                ax.errorbar(g.n, g[column], yerr=np.nan_to_num(err), fmt=marker + "-",
                            color=colour, alpha=0.8 if game == "spatial" else 0.5,
                            capsize=3, label=f"{where}, {game}")
        ax.set_xscale("log")
        ax.set(xlabel="robots N", ylabel="robots per m² (mean after warm-up, 95 % CI)",
               title="crowding in the areas", ylim=(0, None))
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)


def _summary_table(summary: pd.DataFrame) -> list[str]:
    def iv(r, column: str, digits: int) -> str:  # inf: half the runs or more censored
        return "not reached" if math.isinf(getattr(r, column)) else _fmt(r, column, digits)

    lines = ["| game | N | runs | converged | censored (no t* by 12000 s) | t* - t_warmup "
             "(s), Kaplan-Meier median | games until t*, Kaplan-Meier median | classed "
             "runs | OO | OX | XO | XX |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in summary.itertuples():
        lines.append(
            f"| {r.game} | {r.n} | {r.runs} | {r.converged} | {r.censored} | "
            f"{iv(r, 't_km', 0)} | {iv(r, 'games_km', 0)} | {r.classed} | "
            + " | ".join(iv(r, cls, 2) for cls in CLASSES) + " |")
    return [*lines, "", "Medians and their 95 % intervals are Kaplan-Meier's (log-log "
            "interval), a run that never converged counting as censored at its end; class "
            "shares are over the classed runs (a run whose last two words tie splits its "
            "weight), with Clopper-Pearson intervals."]


def _bent(local: pd.DataFrame, column: str) -> bool:
    """Whether two of the local exponents of ``column`` have disjoint intervals (one power
    law over the range would give them a common value)."""
    return len(local) > 0 and local[f"{column}_lo"].max() > local[f"{column}_hi"].min()


def _fits(fits: pd.DataFrame) -> str:
    """The exponents over every size with their intervals and where the mean field's 1.5
    falls; then whether the local exponents agree with one power law."""
    parts = []
    for r in _overall(fits).itertuples():
        if not np.isfinite(r.t):
            continue
        where = ("below" if r.games_hi < MEAN_FIELD_GAMES else "above"
                 if r.games_lo > MEAN_FIELD_GAMES else "not distinguishable from")
        parts.append(f"{r.game}: t* - t_warmup ~ N^{r.t:.2f} [{r.t_lo:.2f}, {r.t_hi:.2f}], "
                     f"games to t* ~ N^{r.games:.2f} [{r.games_lo:.2f}, {r.games_hi:.2f}] "
                     f"({where} the mean field's {MEAN_FIELD_GAMES}; {r.runs} runs at "
                     f"{r.sizes} sizes)")
    if not parts:
        return "too few converged runs to fit"
    text = "; ".join(parts)
    local = fits.drop(_overall(fits).index)
    if local.empty:
        return text
    bent = []
    for game, g in local.groupby("game"):
        for column, what in (("t", "time"), ("games", "games")):
            if _bent(g, column):
                bent.append(f"{game} {what}")
    text += (". Local exponents between consecutive sizes (the table after this list): "
             + ("their intervals are disjoint for " + ", ".join(bent) + ", so one power law "
                "does not describe the whole range there and its exponent is an average "
                "over it" if bent else "their intervals overlap, as one power law over the "
                "whole range would have them"))
    return text


def _local_table(fits: pd.DataFrame) -> list[str]:
    local = fits.drop(_overall(fits).index)
    if local.empty:
        return []
    lines = ["| game | from N | to N | exponent of t* - t_warmup | exponent of games to t* |",
             "|---|---|---|---|---|"]
    for r in local.itertuples():
        lines.append(f"| {r.game} | {r.n_from} | {r.n_to} | "
                     f"{_fmt(r, 't')} | {_fmt(r, 'games')} |")
    return ["Local exponents, each from the runs at two consecutive sizes (the same model, "
            "95 % intervals):", "", *lines, ""]


def _rates(summary: pd.DataFrame) -> str:
    return "; ".join(f"{game}: " + ", ".join(f"{_fmt(r, 'rate_median', 3)} at N = {r.n}"
                                             for r in g.itertuples())
                     for game, g in summary.groupby("game"))


def bias_rows(summary: pd.DataFrame) -> pd.DataFrame:
    """At each N both games ran: the share of classed runs whose final word's first letter
    is O (it names the selected source) in the spatial and in the classic game, their
    difference with Newcombe's 95 % interval, the two-proportion z, its two-sided p and
    Holm's adjustment of p for the sizes compared (the family of this arena's tests)."""
    from scipy.stats import norm
    from statsmodels.stats.multitest import multipletests

    from analysis.stats import share_difference

    by_game = {game: g.set_index("n") for game, g in summary.groupby("game")}
    if not {"classic", "spatial"} <= set(by_game):
        return pd.DataFrame()
    c, s = by_game["classic"], by_game["spatial"]
    rows = []
    for n in (n for n in s.index if n in c.index):
        po_s = s.loc[n, "oo"] + s.loc[n, "ox"]
        po_c = c.loc[n, "oo"] + c.loc[n, "ox"]
        n_s, n_c = int(s.loc[n, "classed"]), int(c.loc[n, "classed"])
        pooled = (po_s * n_s + po_c * n_c) / (n_s + n_c)
        se = math.sqrt(pooled * (1 - pooled) * (1 / n_s + 1 / n_c)) if n_s and n_c else 0
        z = (po_s - po_c) / se if se > 0 else math.nan
        diff = share_difference(po_s * n_s, n_s, po_c * n_c, n_c)
        rows.append({"n": n, "po_spatial": po_s, "po_classic": po_c, "diff": po_s - po_c,
                     "lo": diff.lo, "hi": diff.hi, "z": z,
                     "p": 2 * norm.sf(abs(z)) if math.isfinite(z) else math.nan,
                     "oo_spatial": s.loc[n, "oo"], "oo_classic": c.loc[n, "oo"],
                     "classed_spatial": n_s, "classed_classic": n_c})
    rows = pd.DataFrame(rows)
    tested = rows.p.notna()
    rows["p_holm"] = math.nan
    if tested.any():
        rows.loc[tested, "p_holm"] = multipletests(rows.p[tested], method="holm")[1]
    return rows


def _p(p: float) -> str:
    """'= 0.012', or '< 0.001'."""
    return "< 0.001" if p < 0.001 else f"= {p:.3f}"


def _bias(summary: pd.DataFrame) -> str | None:
    """The spatial game's bias against the classic game's at each N, or None."""
    rows = bias_rows(summary)
    if rows.empty:
        return None
    parts = [f"N = {r.n}: first letter O (w_f names the selected source) in "
             f"{r.po_spatial:.2f} of spatial against {r.po_classic:.2f} of classic runs "
             f"(difference {r.diff:+.2f}, 95 % interval [{r.lo:+.2f}, {r.hi:+.2f}], "
             f"z = {r.z:.1f}, Holm-adjusted p {_p(r.p_holm)}), OO {r.oo_spatial:.2f} against "
             f"{r.oo_classic:.2f} ({r.classed_spatial} and {r.classed_classic} classed runs)"
             for r in rows.itertuples()]
    beyond = rows.n[rows.z.abs() > 2].tolist()
    held = rows.n[rows.p_holm < 0.05].tolist()
    if beyond:
        verdict = (f" The difference is beyond |z| = 2 at N = {', '.join(map(str, beyond))}, "
                   f"of {len(rows)} sizes compared (each passes by chance with probability "
                   "about 0.05); " + (
                       f"after Holm's correction for the {len(rows)} sizes it holds at "
                       f"N = {', '.join(map(str, held))} (adjusted p < 0.05)." if held else
                       f"after Holm's correction for the {len(rows)} sizes it holds at none "
                       "(every adjusted p >= 0.05)."))
    else:
        verdict = (" At no N is the difference beyond |z| = 2: these runs detect no bias "
                   "of the spatial game at any scale, and the intervals above bound how "
                   "large one could be.")
    sizes = rows[["classed_spatial", "classed_classic"]].to_numpy().ravel()
    se_of = {int(n): math.sqrt(0.25 / n) for n in sorted({sizes.max(), sizes.min()}) if n}
    return ("The spatial game's bias (its final word names the selected source more often "
            "than the classic game's): " + "; ".join(parts) + ". z is the two-proportion z "
            "statistic (|z| > 2: a difference unlikely by chance), the interval Newcombe's; "
            "with n classed runs a share has a standard error of at most sqrt(0.25 / n), "
            + " and ".join(f"{v:.2f} at n = {n}" for n, v in se_of.items()) + "." + verdict)


def _censored(summary: pd.DataFrame) -> str:
    censored = summary[summary.censored > 0]
    if len(censored):
        return ("Censored runs (no convergence by 12000 s): " + "; ".join(
            f"{r.game} N = {r.n}: {r.censored} of {r.runs}" for r in censored.itertuples())
            + ". Their convergence times are unknown: they enter the Kaplan-Meier medians "
            "and the exponents as censored at their end, and the class shares and hearing "
            "rates are over converged runs.")
    return "Every run converged before t_max: no censored run."


def _arena_in_short(label: str, summary: pd.DataFrame, fits: pd.DataFrame,
                    occupancy: pd.DataFrame | None) -> str:
    """One arena's findings in a sentence or three, every number from the summaries."""
    parts = []
    if occupancy is not None and not occupancy.empty and occupancy.density_nest.notna().all():
        g = occupancy.sort_values("n").groupby("n").density_nest.mean()
        parts.append(f"the nest holds {g.iloc[0]:.1f} robots per m² at N = {g.index[0]} and "
                     f"{g.iloc[-1]:.1f} at N = {g.index[-1]}")
    for r in _overall(fits).itertuples():
        if np.isfinite(r.t):
            local = fits[(fits.game == r.game) & ~fits.index.isin(_overall(fits).index)]
            shape = ""
            if _bent(local, "t"):
                shape = (f" (not one power law: the local exponent runs from "
                         f"{local.t.iloc[0]:.2f} to {local.t.iloc[-1]:.2f})")
            parts.append(f"{r.game}: convergence time ~ N^{_fmt(r, 't')}{shape}, games to "
                         f"convergence ~ N^{_fmt(r, 'games')}")
    rows = bias_rows(summary)
    if not rows.empty:
        beyond = rows.n[rows.z.abs() > 2].tolist()
        held = rows.n[rows.p_holm < 0.05].tolist()
        each = ", ".join(f"{r.diff:+.2f} [{r.lo:+.2f}, {r.hi:+.2f}] at N = {int(r.n)} "
                         f"({r.classed_spatial} and {r.classed_classic} runs)"
                         for r in rows.itertuples())
        parts.append(
            "the spatial game's bias (the share of final words naming the selected source, "
            f"spatial minus classic: {each}) is " + (
                f"beyond |z| = 2 at N = {', '.join(map(str, beyond))} of {len(rows)} sizes, "
                + (f"and holds after Holm's correction at N = {', '.join(map(str, held))}"
                   if held else "and at none after Holm's correction")
                if beyond else f"beyond |z| = 2 at none of the {len(rows)} sizes"))
    return f"- **{label}**: " + "; ".join(parts) + "."


IN_SHORT = "## In short"


def _section(lines: list[str], heading: str) -> tuple[int, int] | None:
    """Where the section under ``heading`` is: its heading's line and the next "## "
    heading's (or the end), or None without it."""
    if heading not in lines:
        return None
    start = lines.index(heading)
    end = next((i for i in range(start + 1, len(lines)) if lines[i].startswith("## ")),
               len(lines))
    return start, end


def in_short(page: str) -> list[str]:
    """The "In short" section of a generated page (its heading excluded), or []."""
    lines = page.splitlines()
    where = _section(lines, IN_SHORT)
    return lines[where[0] + 1:where[1]] if where else []


AT_SCALE = "## At scale"
FIGURES = ("results_scale.png", "results_scale_similar.png")


def at_scale_section(page: str, folder: Path) -> list[str]:
    """docs/results.md's short reading of the scale study: the "In short" section of the
    generated page ``page`` (docs/results_scale.md, in ``folder``) and its figures; []
    when the page has none. ``analysis.report`` writes it and ``make scale-study``
    refreshes it, both from the same page."""
    short = in_short(page)
    while short and not short[-1].strip():
        short = short[:-1]
    if not short:
        return []
    figures = [f"![the naming games at scale, {name.removesuffix('.png')}]({name})"
               for name in FIGURES if (folder / name).is_file()]
    return [AT_SCALE, "", "The scale study in short, copied from [results_scale.md]"
            "(results_scale.md), where every number comes from its own database "
            "(`make scale-study`, which also refreshes this section); 95 % intervals.",
            *short, "", *[line for f in figures for line in (f, "")]]  # one blank at the end


def refresh_at_scale(results: Path, page: str) -> bool:
    """Replace the "At scale" section of ``results`` (if it has one) with the one of
    ``page``; True if the file changed."""
    if not results.is_file():
        return False
    lines = results.read_text().splitlines()
    where = _section(lines, AT_SCALE)
    if where is None:
        return False
    start, end = where
    fresh = lines[:start] + at_scale_section(page, results.parent) + lines[end:]
    if fresh == lines:
        return False
    results.write_text("\n".join(fresh) + "\n")
    return True


def render(summary: pd.DataFrame, fits: pd.DataFrame, db: Path, figure_name: str,
           occupancy: pd.DataFrame | None = None,
           similar: tuple[pd.DataFrame, pd.DataFrame, pd.DataFrame | None, str] | None = None,
           contacts: pd.DataFrame | None = None) -> str:
    """The page: the scaled arena (``summary``, its ``exponents``, ``occupancy``) and,
    given ``similar`` (its summary, exponents, occupancy and figure), a section on the
    similar arena, with ``contacts`` (``summarise_contacts``) if given."""
    lines = [
        "# The naming games at scale", "",
        f"Generated by `make scale-study` (analysis/scale.py) from `{db}`: do not edit by "
        "hand. Both naming games (docs/model.md §5) with strong cross-inhibition and "
        "P_s = 0.001 on the scaled arena (`arena_scale: density`, docs/model.md §1.1), "
        "each run stopped at convergence t* or at t_max = 12000 s (censored). Experiment "
        "files: `configs/scale/naming_n*.yaml`; the number of runs per N is the study's "
        "compute budget (fewer at the largest N).", "", IN_SHORT, "",
        _arena_in_short("Scaled arena (`arena_scale: density`)", summary, fits, occupancy)]
    if similar is not None and not similar[0].empty:
        lines.append(_arena_in_short("Similar arena (`arena_scale: similar`)", *similar[:3]))
    lines += ["", "## The scaled arena", "", *_summary_table(summary)]
    lines += ["", f"![convergence and classes against N]({figure_name})", ""]
    if occupancy is not None and not occupancy.empty:
        lines += _occupancy_table(occupancy, "density", "###")
    lines += ["### Reading", "",
              "- Fitted exponents with 95 % intervals (a Weibull accelerated-failure-time "
              "model of every run's time, and of its games, on log10 N; censored runs "
              "enter as censored): " + _fits(fits) + ". The reference is the minimal "
              "naming game in the mean-field case (every agent can meet every other, a "
              "complete graph), whose convergence takes a number of games growing as N^1.5 "
              "(Baronchelli, Felici, Loreto, Caglioti and Steels, *Sharp transition towards "
              "shared vocabularies in multi-agent systems*, J. Stat. Mech. (2006) P06014); "
              "on low-dimensional static lattices it is slower, N^(1 + 2/d) games "
              "(Baronchelli, Dall'Asta, Barrat and Loreto, Phys. Rev. E 73, 015102(R), "
              "2006). Here every robot speaks at its own rate P_s per step, so games per "
              "second grow with N and a mean-field swarm would converge in a time growing "
              "as N^0.5.",
              "- Games heard per robot and second until t* (median over converged runs, "
              "95 % interval from order statistics): " + _rates(summary) + "."
              + _time_reading(fits, summary) + _crowding_reading(occupancy)]
    bias = _bias(summary)
    if bias:
        lines.append("- " + bias)
    lines += ["- " + _censored(summary), "", *_local_table(fits)]
    if similar is not None and not similar[0].empty:
        lines += _similar_section(*similar, contacts)
    return "\n".join(lines)


def _similar_section(summary: pd.DataFrame, fits: pd.DataFrame,
                     occupancy: pd.DataFrame | None, figure_name: str,
                     contacts: pd.DataFrame | None = None) -> list[str]:
    """The same study on the similar arena, where the crowding stays the paper's."""
    lines = ["## The similar arena", "",
             "The same games on the similar arena (`arena_scale: similar`, docs/model.md "
             "§1.1): every length of the world and the robots' speed multiplied by "
             "k = sqrt(N / 50), so that each area keeps the paper's share of the swarm and "
             "its robots per square metre. What grows with N is then the swarm alone, not "
             "its crowding. Experiment files: `configs/scale/similar_n*.yaml`.", "",
             *_summary_table(summary), "",
             f"![convergence and classes against N, similar arena]({figure_name})", ""]
    if occupancy is not None and not occupancy.empty:
        lines += _occupancy_table(occupancy, "similar", "###")
    lines += _contacts_section(contacts)
    lines += ["### Reading", "",
              "- Fitted exponents (as above): " + _fits(fits) + ".",
              "- Games heard per robot and second until t* (as above): "
              + _rates(summary) + "."]
    bias = _bias(summary)
    if bias:
        lines.append("- " + bias)
    return [*lines, "- " + _censored(summary), "", *_local_table(fits)]


def _occupancy_table(occupancy: pd.DataFrame, arena: str = "density",
                     heading: str = "##") -> list[str]:
    from analysis.stats import fmt_share

    lines = [f"{heading} Where the robots are", "",
             "Each run's mean over its snapshots from the end of warm-up on (`n_in_nest`, "
             "`n_in_sources` of the snapshots table); the table gives the mean over runs "
             "with its 95 % Student-t interval. Robots per m² divide by the run's own areas "
             f"(the nest, the two sources together), which `arena_scale: {arena}` makes "
             "grow in proportion to N.", "",
             "| game | N | runs | share in the nest | share in the sources | share between "
             "| robots per m² in the nest | robots per m² in the sources |",
             "|---|---|---|---|---|---|---|---|"]
    for r in occupancy.itertuples():
        lines.append(f"| {r.game} | {r.n} | {r.runs} | {fmt_share(_iv(r, 'share_nest'))} | "
                     f"{fmt_share(_iv(r, 'share_sources'))} | "
                     f"{fmt_share(_iv(r, 'share_between'))} | "
                     f"{_fmt(r, 'density_nest', 1)} | {_fmt(r, 'density_sources', 1)} |")
    return [*lines, ""]


def _time_reading(fits: pd.DataFrame, summary: pd.DataFrame) -> str:
    """Which way convergence time goes with N, and whether robots hear more often, read
    from the exponents' and the rates' intervals."""
    falls = [r.game for r in _overall(fits).itertuples() if r.t_hi < 0]
    if not falls:
        return ""
    text = (f" Convergence time falls with N ({', '.join(falls)}: the exponent's interval "
            "is below 0) while the number of games grows")
    hear_more = []
    for game in falls:
        g = summary[summary.game == game].sort_values("n")
        if len(g) >= 2 and g.rate_median_lo.iloc[-1] > g.rate_median_hi.iloc[0]:
            hear_more.append(game)
    if hear_more == falls:
        text += (": a robot hears more games per second at the largest N than at the "
                 "smallest (the rates' intervals do not overlap)")
    return text + "."


def _crowding_reading(occupancy: pd.DataFrame | None) -> str:
    """Why robots hear more often at larger N, from the measured occupancy."""
    if occupancy is None or occupancy.empty or occupancy.density_nest.isna().all():
        return (" The snapshots of this database do not record where the robots are "
                "(`n_in_nest`, `n_in_sources`), so the crowding is not measured here.")
    parts, growth = [], []
    for game, g in occupancy.groupby("game"):
        g = g.sort_values("n")
        if len(g) < 2:
            continue
        first, last = g.iloc[0], g.iloc[-1]
        parts.append(f"{game}: {100 * first.share_nest:.0f} % of the swarm in the nest at "
                     f"N = {first.n} against {100 * last.share_nest:.0f} % at N = {last.n}, "
                     f"{first.density_nest:.1f} against {last.density_nest:.1f} robots per "
                     f"m² there (x{last.density_nest / first.density_nest:.1f})")
        growth.append(last.density_nest > first.density_nest
                      and last.share_nest > first.share_nest)
    if not parts:
        return ""
    if not all(growth):
        return (" Where the robots are (above): " + "; ".join(parts) + ".")
    return (" The reason, measured (\"Where the robots are\" above): the scaled arena keeps "
            "the paper's area per robot in each area, not its share of the swarm. The "
            "robots spend a growing share of their time in the nest, which is k times "
            "wider (docs/model.md §1.1), so the nest grows more crowded with N: "
            + "; ".join(parts) + ". More neighbours in range means more hearers per "
            "broadcast.")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m analysis.scale",
                                     description=__doc__.splitlines()[0])
    parser.add_argument("db", type=Path)
    parser.add_argument("--out", type=Path, default=Path("docs/results_scale.md"))
    parser.add_argument("--figures", type=Path, default=Path("docs"))
    args = parser.parse_args(argv)
    all_runs = load_runs(args.db)
    runs = all_runs[all_runs.arena_scale == "density"]
    if runs.empty:
        raise SystemExit(f"{args.db}: no runs of the scale_naming_n* experiments")
    occ = load_occupancy(args.db)
    args.figures.mkdir(parents=True, exist_ok=True)
    written = []

    def draw(summary: pd.DataFrame, occupancy: pd.DataFrame, fits: pd.DataFrame,
             name: str) -> str:
        path = args.figures / name
        figure(summary, path, occupancy, fits)
        written.append(path)
        return str(Path("..") / path if args.out.parent != args.figures else Path(name))

    summary, fits = summarise(runs), exponents(runs)
    occupancy = summarise_occupancy(occ[occ.arena_scale == "density"])
    rel = draw(summary, occupancy, fits, "results_scale.png")
    similar = None
    s_runs = all_runs[all_runs.arena_scale == "similar"]
    if len(s_runs):
        s_summary, s_fits = summarise(s_runs), exponents(s_runs)
        s_occupancy = summarise_occupancy(occ[occ.arena_scale == "similar"])
        similar = (s_summary, s_fits, s_occupancy,
                   draw(s_summary, s_occupancy, s_fits, "results_scale_similar.png"))
    contacts = load_contacts(args.db)
    contacts = summarise_contacts(contacts) if len(contacts) else None
    page = render(summary, fits, args.db, rel, occupancy, similar, contacts)
    args.out.write_text(page)
    results = args.out.parent / "results.md"
    if refresh_at_scale(results, page):
        written.append(results)
    print(f"-> {args.out}, " + ", ".join(map(str, written)))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
