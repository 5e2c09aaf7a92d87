"""``make scale-study``: the naming games against N on the scaled arena -> docs/results_scale.md.

Reads the runs of the ``scale_naming_n*`` experiments (configs/scale/) from a database
and writes a generated markdown section with its figure: convergence time and games to
convergence against N with fitted exponents beside the mean-field naming game's, the
class distribution of the last two words (OO/OX/XO/XX) against N, and a short reading.
Unconverged runs are censored at t_max and reported as such, never dropped silently.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np
import pandas as pd

RUNS_SQL = """
SELECT r.run_id, r.n_robots, r.game, r.seed, r.converged, r.t_conv, r.t_end, r.t_max,
       r.t_warmup, r.w_oo, r.w_ox, r.w_xo, r.w_xx, r.wall_s, r.n_words_created,
       coalesce(g.games, 0) AS games
FROM runs r
LEFT JOIN (SELECT run_id, count(*) AS games FROM games GROUP BY run_id) g USING (run_id)
WHERE r.experiment LIKE 'scale_naming_n%' AND r.status = 'ok'
ORDER BY r.n_robots, r.game, r.seed
"""
MEAN_FIELD_GAMES = 1.5  # minimal naming game, complete graph: t_conv ~ N^1.5 games


def load_runs(db: Path) -> pd.DataFrame:
    from abm.store import Store

    with Store(db, read_only=True) as store:
        return store.query(RUNS_SQL)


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


def figure(summary: pd.DataFrame, out: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 3, figsize=(14, 4))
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
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)


def render(summary: pd.DataFrame, db: Path, figure_name: str) -> str:
    lines = [
        "# The naming games at scale", "",
        f"Generated by `make scale-study` (analysis/scale.py) from `{db}`: do not edit by "
        "hand. Both naming games (docs/model.md §5) with strong cross-inhibition and "
        "P_s = 0.001 on the scaled arena (`arena_scale: density`, docs/model.md §1.1), "
        "each run stopped at convergence t* or at t_max = 12000 s (censored). Experiment "
        "files: `configs/scale/naming_n*.yaml`; the number of runs per N is the study's "
        "compute budget (fewer at the largest N).", "",
        "| game | N | runs | converged | censored (no t* by 12000 s) | median t* - t_warmup "
        "(s), converged | median with censored | median games to t* | classed runs | OO | "
        "OX | XO | XX |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in summary.itertuples():
        med_c = "> t_max" if math.isinf(r.t_conv_median_censored) else \
            f"{r.t_conv_median_censored:.0f}"
        lines.append(
            f"| {r.game} | {r.n} | {r.runs} | {r.converged} | {r.censored} | "
            f"{r.t_conv_median:.0f} | {med_c} | {r.games_median:.0f} | {r.classed} | "
            f"{r.oo:.2f} | {r.ox:.2f} | {r.xo:.2f} | {r.xx:.2f} |")
    lines += ["", f"![convergence and classes against N]({figure_name})", ""]
    fits = []
    for game, g in summary.groupby("game"):
        g = g.dropna(subset=["t_conv_median", "games_median"])
        if len(g) >= 2:
            fits.append(f"{game}: t* - t_warmup ~ N^{slope(g.n, g.t_conv_median):.2f}, games "
                        f"to t* ~ N^{slope(g.n, g.games_median):.2f}")
    lines += ["## Reading", "",
              "- Fitted exponents (least squares on log medians of converged runs): "
              + "; ".join(fits) + ". The reference is the minimal naming game in the "
              "mean-field case (every agent can meet every other, a complete graph), whose "
              "convergence takes a number of games growing as N^1.5 (Baronchelli, Felici, "
              "Loreto, Caglioti and Steels, *Sharp transition towards shared vocabularies "
              "in multi-agent systems*, J. Stat. Mech. (2006) P06014); on low-dimensional "
              "static lattices it is slower, N^(1 + 2/d) games (Baronchelli, Dall'Asta, "
              "Barrat and Loreto, Phys. Rev. E 73, 015102(R), 2006). Here every robot "
              "speaks at its own rate P_s per step, so games per second grow with N and a "
              "mean-field swarm would converge in a time growing as N^0.5."]
    rates = "; ".join(
        f"{game}: " + ", ".join(f"{r.rate_median:.3f} at N = {r.n}" for r in g.itertuples())
        for game, g in summary.groupby("game"))
    lines.append("- Games heard per robot and second until t* (median over converged runs): "
                 + rates + ". Robots hear more often as N grows, which is why convergence "
                 "time falls with N while the number of games grows (more slowly than in "
                 "the mean-field game). A likely reason, not measured here: the density in "
                 "each area is the paper's, but the areas grow faster than the trips between "
                 "them (docs/model.md §1.1), so a robot spends more of its time in the "
                 "crowded areas.")
    by_game = {game: g.set_index("n") for game, g in summary.groupby("game")}
    if {"classic", "spatial"} <= set(by_game):
        c, s = by_game["classic"], by_game["spatial"]
        common = [n for n in s.index if n in c.index]
        parts = []
        for n in common:
            po_s = s.loc[n, "oo"] + s.loc[n, "ox"]
            po_c = c.loc[n, "oo"] + c.loc[n, "ox"]
            n_s, n_c = int(s.loc[n, "classed"]), int(c.loc[n, "classed"])
            pooled = (po_s * n_s + po_c * n_c) / (n_s + n_c)
            se = math.sqrt(pooled * (1 - pooled) * (1 / n_s + 1 / n_c)) if n_s and n_c else 0
            z = (po_s - po_c) / se if se > 0 else math.nan
            parts.append(f"N = {n}: first letter O (w_f names the selected source) in "
                         f"{po_s:.2f} of spatial against {po_c:.2f} of classic runs "
                         f"(difference {po_s - po_c:+.2f}, z = {z:.1f}), OO "
                         f"{s.loc[n, 'oo']:.2f} against {c.loc[n, 'oo']:.2f} "
                         f"({n_s} and {n_c} classed runs)")
        lines.append("- The spatial game's bias (its final word names the selected source "
                     "more often than the classic game's): " + "; ".join(parts) + ". z is the "
                     "two-proportion z statistic (|z| > 2: a difference unlikely by chance); "
                     "with n classed runs a share has a standard error of about "
                     "sqrt(p (1 - p) / n), 0.05 at n = 100 and 0.2 at n = 6.")
    censored = summary[summary.censored > 0]
    if len(censored):
        lines.append("- Censored runs (no convergence by 12000 s): " + "; ".join(
            f"{r.game} N = {r.n}: {r.censored} of {r.runs}" for r in censored.itertuples())
            + ". Their convergence times are unknown and left out of the medians of "
            "converged runs; the median with censored runs counts them as longer.")
    else:
        lines.append("- Every run converged before t_max: no censored run.")
    lines.append("")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m analysis.scale",
                                     description=__doc__.splitlines()[0])
    parser.add_argument("db", type=Path)
    parser.add_argument("--out", type=Path, default=Path("docs/results_scale.md"))
    parser.add_argument("--figures", type=Path, default=Path("docs"))
    args = parser.parse_args(argv)
    runs = load_runs(args.db)
    if runs.empty:
        raise SystemExit(f"{args.db}: no runs of the scale_naming_n* experiments")
    summary = summarise(runs)
    args.figures.mkdir(parents=True, exist_ok=True)
    fig_path = args.figures / "results_scale.png"
    figure(summary, fig_path)
    rel = Path("..") / fig_path if args.out.parent != args.figures else Path(fig_path.name)
    args.out.write_text(render(summary, args.db, str(rel)))
    print(f"-> {args.out}, {fig_path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
