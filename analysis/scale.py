"""``make scale-study``: the naming games against N on the scaled arena -> docs/results_scale.md.

Reads the runs of the ``scale_naming_n*`` experiments (configs/scale/) from a database
and writes a generated markdown section with its figure: convergence time and games to
convergence against N with fitted exponents beside the mean-field naming game's, the
class distribution of the last two words (OO/OX/XO/XX) against N, where the robots are
(shares of the swarm and robots per square metre in the nest and in the sources, from
the snapshots), and a short reading; then the same on the similar arena
(``scale_similar_n*``, ``arena_scale: similar``), where the crowding stays the paper's.
Unconverged runs are censored at t_max and reported as such, never dropped silently.
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

import numpy as np
import pandas as pd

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


OCCUPANCY = ("share_nest", "share_sources", "share_between", "density_nest", "density_sources")


def summarise_occupancy(occ: pd.DataFrame) -> pd.DataFrame:
    """One row per (game, N): the mean over runs of each occupancy column, with its 95 %
    Student-t interval (``<column>_lo``, ``<column>_hi``)."""
    from analysis import stats

    rows = []
    for (game, n), g in occ.groupby(["game", "n_robots"]):
        row = {"game": game, "n": int(n), "runs": int(g[OCCUPANCY[0]].notna().sum())}
        for column in OCCUPANCY:
            iv = stats.mean(g[column])
            row.update({column: iv.estimate, f"{column}_lo": iv.lo, f"{column}_hi": iv.hi})
        rows.append(row)
    return pd.DataFrame(rows)


def slope(ns, values) -> float:
    lx, ly = np.log(np.asarray(ns, float)), np.log(np.asarray(values, float))
    return float(np.polyfit(lx, ly, 1)[0]) if len(lx) >= 2 else math.nan


def summarise(runs: pd.DataFrame) -> pd.DataFrame:
    """One row per (game, N): counts, censoring, medians, class shares."""
    rows = []
    for (game, n), g in runs.groupby(["game", "n_robots"]):
        conv = g[g.converged.fillna(False).astype(bool)]
        t_since = (conv.t_conv - conv.t_warmup).to_numpy()
        censored = len(g) - len(conv)
        # the median with censored runs counted as longer than any converged one
        all_t = np.concatenate([t_since, np.full(censored, np.inf)])
        med_all = float(np.median(all_t)) if censored < len(g) / 2 else math.inf
        weights = conv[["w_oo", "w_ox", "w_xo", "w_xx"]].astype(float)
        classed = weights.dropna()
        shares = classed.sum() / len(classed) if len(classed) else weights.sum() * math.nan
        rows.append({
            "game": game, "n": int(n), "runs": len(g), "converged": len(conv),
            "censored": censored, "t_conv_median": float(np.median(t_since)) if len(conv)
            else math.nan, "t_conv_median_censored": med_all,
            "games_median": float(np.median(conv.games)) if len(conv) else math.nan,
            # games a robot takes part in as hearer, per second of communication
            "rate_median": float(np.median(conv.games / (n * (conv.t_conv - conv.t_warmup))))
            if len(conv) else math.nan,
            "classed": len(classed),
            "oo": shares.get("w_oo", math.nan), "ox": shares.get("w_ox", math.nan),
            "xo": shares.get("w_xo", math.nan), "xx": shares.get("w_xx", math.nan),
            "wall_s_mean": float(g.wall_s.mean()),
        })
    return pd.DataFrame(rows)


def figure(summary: pd.DataFrame, out: Path, occupancy: pd.DataFrame | None = None) -> None:
    """Convergence time, games to convergence and classes against N; with ``occupancy``
    (``summarise_occupancy``) a fourth panel: robots per square metre in the nest and in
    the sources against N."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    panels = 3 if occupancy is None or occupancy.empty else 4
    fig, axes = plt.subplots(1, panels, figsize=(4.7 * panels, 4))
    for game, g in summary.groupby("game"):
        axes[0].loglog(g.n, g.t_conv_median, "o-",
                       label=f"{game}: N^{slope(g.n, g.t_conv_median):.2f}")
        axes[1].loglog(g.n, g.games_median, "o-",
                       label=f"{game}: N^{slope(g.n, g.games_median):.2f}")
    ns = np.array(sorted(summary.n.unique()), float)
    if len(ns) and summary.games_median.notna().any():
        ref = summary.games_median.dropna().iloc[0] * (ns / ns[0]) ** MEAN_FIELD_GAMES
        axes[1].loglog(ns, ref, "k:", label="mean field N^1.5")
    axes[0].set(xlabel="robots N", ylabel="median t* - t_warmup (s), converged runs",
                title="convergence time")
    axes[1].set(xlabel="robots N", ylabel="median games played until t*",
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
    lines = ["| game | N | runs | converged | censored (no t* by 12000 s) | median t* - "
             "t_warmup (s), converged | median with censored | median games to t* | classed "
             "runs | OO | OX | XO | XX |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in summary.itertuples():
        med_c = "> t_max" if math.isinf(r.t_conv_median_censored) else \
            f"{r.t_conv_median_censored:.0f}"
        lines.append(
            f"| {r.game} | {r.n} | {r.runs} | {r.converged} | {r.censored} | "
            f"{r.t_conv_median:.0f} | {med_c} | {r.games_median:.0f} | {r.classed} | "
            f"{r.oo:.2f} | {r.ox:.2f} | {r.xo:.2f} | {r.xx:.2f} |")
    return lines


def _fits(summary: pd.DataFrame) -> str:
    fits = []
    for game, g in summary.groupby("game"):
        g = g.dropna(subset=["t_conv_median", "games_median"])
        if len(g) >= 2:
            fits.append(f"{game}: t* - t_warmup ~ N^{slope(g.n, g.t_conv_median):.2f}, games "
                        f"to t* ~ N^{slope(g.n, g.games_median):.2f}")
    return "; ".join(fits)


def _rates(summary: pd.DataFrame) -> str:
    return "; ".join(
        f"{game}: " + ", ".join(f"{r.rate_median:.3f} at N = {r.n}" for r in g.itertuples())
        for game, g in summary.groupby("game"))


def _bias(summary: pd.DataFrame) -> str | None:
    """The spatial game's bias against the classic game's at each N, or None."""
    from analysis.stats import share_difference

    by_game = {game: g.set_index("n") for game, g in summary.groupby("game")}
    if not {"classic", "spatial"} <= set(by_game):
        return None
    c, s = by_game["classic"], by_game["spatial"]
    common = [n for n in s.index if n in c.index]
    parts, beyond, sizes = [], [], []
    for n in common:
        po_s = s.loc[n, "oo"] + s.loc[n, "ox"]
        po_c = c.loc[n, "oo"] + c.loc[n, "ox"]
        n_s, n_c = int(s.loc[n, "classed"]), int(c.loc[n, "classed"])
        sizes += [n_s, n_c]
        pooled = (po_s * n_s + po_c * n_c) / (n_s + n_c)
        se = math.sqrt(pooled * (1 - pooled) * (1 / n_s + 1 / n_c)) if n_s and n_c else 0
        z = (po_s - po_c) / se if se > 0 else math.nan
        diff = share_difference(po_s * n_s, n_s, po_c * n_c, n_c)
        if abs(z) > 2:
            beyond.append(n)
        parts.append(f"N = {n}: first letter O (w_f names the selected source) in "
                     f"{po_s:.2f} of spatial against {po_c:.2f} of classic runs "
                     f"(difference {po_s - po_c:+.2f}, 95 % interval "
                     f"[{diff.lo:+.2f}, {diff.hi:+.2f}], z = {z:.1f}), OO "
                     f"{s.loc[n, 'oo']:.2f} against {c.loc[n, 'oo']:.2f} "
                     f"({n_s} and {n_c} classed runs)")
    verdict = (f" The difference is beyond |z| = 2 at N = {', '.join(map(str, beyond))}, "
               f"of {len(common)} sizes compared (each passes by chance with probability "
               "about 0.05)." if beyond else
               " At no N is the difference beyond |z| = 2: these runs "
               "detect no bias of the spatial game at any scale, and the intervals "
               "above bound how large one could be.")
    se_of = {n: math.sqrt(0.25 / n) for n in sorted({max(sizes), min(sizes)}) if n}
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
            + ". Their convergence times are unknown and left out of the medians of "
            "converged runs; the median with censored runs counts them as longer.")
    return "Every run converged before t_max: no censored run."


def render(summary: pd.DataFrame, db: Path, figure_name: str,
           occupancy: pd.DataFrame | None = None,
           similar: tuple[pd.DataFrame, pd.DataFrame | None, str] | None = None) -> str:
    """The page: the scaled arena (``summary``, ``occupancy``) and, given ``similar``
    (its summary, occupancy and figure), a section on the similar arena."""
    lines = [
        "# The naming games at scale", "",
        f"Generated by `make scale-study` (analysis/scale.py) from `{db}`: do not edit by "
        "hand. Both naming games (docs/model.md §5) with strong cross-inhibition and "
        "P_s = 0.001 on the scaled arena (`arena_scale: density`, docs/model.md §1.1), "
        "each run stopped at convergence t* or at t_max = 12000 s (censored). Experiment "
        "files: `configs/scale/naming_n*.yaml`; the number of runs per N is the study's "
        "compute budget (fewer at the largest N).", "", *_summary_table(summary)]
    lines += ["", f"![convergence and classes against N]({figure_name})", ""]
    if occupancy is not None and not occupancy.empty:
        lines += _occupancy_table(occupancy)
    lines += ["## Reading", "",
              "- Fitted exponents (least squares on log medians of converged runs): "
              + _fits(summary) + ". The reference is the minimal naming game in the "
              "mean-field case (every agent can meet every other, a complete graph), whose "
              "convergence takes a number of games growing as N^1.5 (Baronchelli, Felici, "
              "Loreto, Caglioti and Steels, *Sharp transition towards shared vocabularies "
              "in multi-agent systems*, J. Stat. Mech. (2006) P06014); on low-dimensional "
              "static lattices it is slower, N^(1 + 2/d) games (Baronchelli, Dall'Asta, "
              "Barrat and Loreto, Phys. Rev. E 73, 015102(R), 2006). Here every robot "
              "speaks at its own rate P_s per step, so games per second grow with N and a "
              "mean-field swarm would converge in a time growing as N^0.5.",
              "- Games heard per robot and second until t* (median over converged runs): "
              + _rates(summary) + ". Robots hear more often as N grows, which is why "
              "convergence time falls with N while the number of games grows (more slowly "
              "than in the mean-field game)." + _crowding_reading(occupancy)]
    bias = _bias(summary)
    if bias:
        lines.append("- " + bias)
    lines += ["- " + _censored(summary), ""]
    if similar is not None and not similar[0].empty:
        lines += _similar_section(*similar)
    return "\n".join(lines)


def _similar_section(summary: pd.DataFrame, occupancy: pd.DataFrame | None,
                     figure_name: str) -> list[str]:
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
    lines += ["### Reading", "",
              "- Fitted exponents (as above): " + _fits(summary) + ".",
              "- Games heard per robot and second until t* (median over converged runs): "
              + _rates(summary) + "."]
    bias = _bias(summary)
    if bias:
        lines.append("- " + bias)
    return [*lines, "- " + _censored(summary), ""]


def _occupancy_table(occupancy: pd.DataFrame, arena: str = "density",
                     heading: str = "##") -> list[str]:
    from analysis.stats import Interval, fmt_share, fmt_value

    def iv(r, column: str) -> Interval:
        return Interval(getattr(r, column), getattr(r, f"{column}_lo"),
                        getattr(r, f"{column}_hi"), r.runs)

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
        lines.append(f"| {r.game} | {r.n} | {r.runs} | {fmt_share(iv(r, 'share_nest'))} | "
                     f"{fmt_share(iv(r, 'share_sources'))} | "
                     f"{fmt_share(iv(r, 'share_between'))} | "
                     f"{fmt_value(iv(r, 'density_nest'), 1)} | "
                     f"{fmt_value(iv(r, 'density_sources'), 1)} |")
    return [*lines, ""]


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

    def draw(summary: pd.DataFrame, occupancy: pd.DataFrame, name: str) -> str:
        path = args.figures / name
        figure(summary, path, occupancy)
        written.append(path)
        return str(Path("..") / path if args.out.parent != args.figures else Path(name))

    summary = summarise(runs)
    occupancy = summarise_occupancy(occ[occ.arena_scale == "density"])
    rel = draw(summary, occupancy, "results_scale.png")
    similar = None
    s_runs = all_runs[all_runs.arena_scale == "similar"]
    if len(s_runs):
        s_summary = summarise(s_runs)
        s_occupancy = summarise_occupancy(occ[occ.arena_scale == "similar"])
        similar = (s_summary, s_occupancy, draw(s_summary, s_occupancy,
                                                "results_scale_similar.png"))
    args.out.write_text(render(summary, args.db, rel, occupancy, similar))
    print(f"-> {args.out}, " + ", ".join(map(str, written)))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
