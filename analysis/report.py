"""results/paper/REPORT.md: every figure of the paper, its claim, and what was measured.

Every number is computed here from the database (never typed in); the claims are the
paper's, paraphrased. Where a claim is crisp enough, a check says whether the measured
numbers bear it out.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from abm.store import Store, read_sql_file
from analysis.figures.category import evolution_table, outcome_table
from analysis.figures.naming import class_table, origin_table, spread_table
from analysis.figures.topology import exchange_table, neighbourhood_summary, neighbourhood_table


@dataclass
class Finding:
    """What one figure's section of the report says."""

    tables: list[str] = field(default_factory=list)   # markdown tables
    checks: list[tuple[str, bool]] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)


def _markdown(df: pd.DataFrame, digits: int = 2) -> str:
    df = df.copy()
    for col in df.columns:
        if col in ("p_s", "r0", "p_sigma", "t", "split_bin"):  # parameters: as given
            df[col] = df[col].map(lambda v: f"{v:g}")
        elif pd.api.types.is_float_dtype(df[col]):
            df[col] = df[col].map(lambda v: "" if pd.isna(v) else f"{v:.{digits}f}")
    header = "| " + " | ".join(str(c) for c in df.columns) + " |"
    rule = "|" + "|".join("---" for _ in df.columns) + "|"
    rows = ["| " + " | ".join(str(v) for v in row) + " |" for row in df.itertuples(index=False)]
    return "\n".join([header, rule, *rows])


def _cond(p_sigma: float) -> str:
    return {0.7: "strong", 0.1: "weak"}.get(round(float(p_sigma), 6), f"{p_sigma:g}")


# ---------------------------------------------------------------------------------------
def nss_end(store: Store) -> Finding:
    t = store.query(read_sql_file("nss_calibration.sql"), {"times": [2000, 6000, 12000]})
    t = t.assign(condition=t.p_sigma.map(_cond))
    f = Finding([_markdown(t[["condition", "t", "runs", "p_o", "p_x", "p_u", "split",
                              "consensus", "median_t48"]], 1)])
    strong = t[(t.p_sigma == 0.7) & (t.t == 12000)]
    weak = t[(t.p_sigma == 0.1) & (t.t == 6000)]
    if len(strong):
        s = strong.iloc[0]
        f.checks.append((f"strong: most runs at consensus by 12000 s ({s.consensus} of "
                         f"{s.runs})", s.consensus > 0.5 * s.runs))
    if len(weak):
        w = weak.iloc[0]
        f.checks.append((f"weak: split along the diagonal at 6000 s ({w.split} of {w.runs} "
                         f"split, {w.p_u:.1f} uncommitted on average)",
                         w.split > 0.5 * w.runs and w.p_u < 5))
    return f


def _shares(df: pd.DataFrame) -> pd.DataFrame:
    total = df[["oo", "ox", "xo", "xx"]].sum(axis=1)
    out = df[["oo", "ox", "xo", "xx"]].div(total, axis=0) * 100
    out.columns = ["OO %", "OX %", "XO %", "XX %"]
    return out.assign(classified=total)


def cv(store: Store) -> Finding:
    data = class_table(store)
    per = pd.concat([data[["game", "p_sigma", "p_s", "runs", "converged"]], _shares(data)],
                    axis=1)
    per = per.assign(condition=per.p_sigma.map(_cond))
    pooled = data.groupby(["game", "p_sigma"])[["oo", "ox", "xo", "xx"]].sum().reset_index()
    pooled = pd.concat([pooled[["game", "p_sigma"]], _shares(pooled)], axis=1)
    pooled = pooled.assign(condition=pooled.p_sigma.map(_cond))
    f = Finding([
        "Pooled over P_s:\n\n" + _markdown(pooled[["game", "condition", "OO %", "OX %", "XO %",
                                                   "XX %", "classified"]], 0),
        "Per P_s:\n\n" + _markdown(per[["game", "condition", "p_s", "runs", "converged",
                                        "OO %", "OX %", "XO %", "XX %"]], 0),
    ])
    for row in pooled.itertuples():
        shares = np.array([row[3], row[4], row[5], row[6]])
        if row.game == "classic":
            f.checks.append((f"classic, {row.condition}: close to uniform (largest gap from "
                             f"25 %: {np.abs(shares - 25).max():.0f} points)",
                             bool(np.abs(shares - 25).max() <= 7)))
        else:
            f.checks.append((f"spatial, {row.condition}: OO favoured ({shares[0]:.0f} %), XX "
                             f"disfavoured ({shares[3]:.0f} %)",
                             bool(shares[0] > 30 and shares[3] < 20)))
            f.checks.append((f"spatial, {row.condition}: OX + XO about 40 % "
                             f"({shares[1] + shares[2]:.0f} %)",
                             bool(abs(shares[1] + shares[2] - 40) <= 7)))
    sp = pooled[pooled.game == "spatial"].set_index("condition")
    if {"weak", "strong"} <= set(sp.index):
        f.checks.append(("spatial: XX especially disfavoured under weak cross-inhibition "
                         f"(weak {sp.loc['weak', 'XX %']:.0f} %, strong "
                         f"{sp.loc['strong', 'XX %']:.0f} %)",
                         bool(sp.loc["weak", "XX %"] < sp.loc["strong", "XX %"])))
    return f


def cv_spread(store: Store) -> Finding:
    data = spread_table(store)
    data = data.assign(part=np.where(data.split_bin < 0.2, "decided (< 0.2)",
                                     np.where(data.split_bin >= 0.3, "split (>= 0.3)", "middle")))
    g = data.groupby(["game", "p_sigma", "part"])[["runs", "oo", "ox", "xo", "xx"]].sum()
    g = g.reset_index()
    table = pd.concat([g[["game", "p_sigma", "part", "runs"]], _shares(g).drop(
        columns="classified")], axis=1)
    table = table.assign(condition=table.p_sigma.map(_cond))
    f = Finding([_markdown(table[["game", "condition", "part", "runs", "OO %", "OX %", "XO %",
                                  "XX %"]], 0)])
    for (game, cond), rows in table.groupby(["game", "condition"]):
        rows = rows.set_index("part")
        if {"decided (< 0.2)", "split (>= 0.3)"} <= set(rows.index) and game == "spatial":
            d, s = rows.loc["decided (< 0.2)"], rows.loc["split (>= 0.3)"]
            f.checks.append((f"spatial, {cond}: matching (OO) more common when decided "
                             f"({d['OO %']:.0f} % vs {s['OO %']:.0f} % when split), "
                             f"completeness (OX + XO) when split ({s['OX %'] + s['XO %']:.0f} %"
                             f" vs {d['OX %'] + d['XO %']:.0f} %)",
                             bool(d["OO %"] > s["OO %"]
                                  and s["OX %"] + s["XO %"] > d["OX %"] + d["XO %"])))
    return f


def disco(store: Store) -> Finding:
    data = origin_table(store, step=100.0)
    final = data[data.t == data.t.max()].pivot_table(index=["game", "p_sigma", "p_s"],
                                                     columns="origin", values="fraction")
    final = final.reset_index()
    final = final.assign(condition=final.p_sigma.map(_cond))
    cols = [c for c in ("Cr-Un", "Cr-Co", "Re-Un", "Re-Co") if c in final.columns]
    f = Finding([_markdown(final[["game", "condition", "p_s", *cols]], 2)])
    for (game, cond), rows in final.groupby(["game", "condition"]):
        rows = rows.sort_values("p_s")
        if game == "classic":
            f.checks.append((f"classic, {cond}: most first words created while uncommitted "
                             f"(Cr-Un {rows['Cr-Un'].min():.2f} to {rows['Cr-Un'].max():.2f})",
                             bool((rows["Cr-Un"] > 0.5).all())))
        else:
            f.checks.append((f"spatial, {cond}: Cr-Co falls and Re-Un grows with P_s "
                             f"(Cr-Co {rows['Cr-Co'].iloc[0]:.2f} -> {rows['Cr-Co'].iloc[-1]:.2f}"
                             f", Re-Un {rows['Re-Un'].iloc[0]:.2f} -> "
                             f"{rows['Re-Un'].iloc[-1]:.2f})",
                             bool(rows["Cr-Co"].iloc[0] > rows["Cr-Co"].iloc[-1]
                                  and rows["Re-Un"].iloc[0] < rows["Re-Un"].iloc[-1])))
            ratio = rows["Cr-Un"].max() / max(rows["Cr-Un"].min(), 1e-9)
            f.checks.append((f"spatial, {cond}: Cr-Un does not depend on P_s (from "
                             f"{rows['Cr-Un'].min():.2f} to {rows['Cr-Un'].max():.2f})",
                             bool(ratio < 1.5)))
    return f


def neigh(store: Store) -> Finding:
    summary = neighbourhood_summary(neighbourhood_table(store))
    committed = summary[summary.locked == "committed"].set_index("locked_p")
    committed = committed.reindex([3, 22, 25])
    table = pd.DataFrame({
        "|P_A|": committed.index,
        "P(no other-population neighbour)": committed.p_no_other.to_numpy(),
        "P(>= 5 own-population neighbours)": committed.p_5_or_more_same.to_numpy(),
        "P(>= 5 neighbours)": committed.p_5_or_more.to_numpy()})
    exploring = float(summary[summary.locked == "exploring"].p_5_or_more.mean())
    f = Finding([_markdown(table, 3), f"All exploring: P(>= 5 neighbours) = {exploring:.3f}."])
    t3, t22 = table.iloc[0], table.iloc[1]
    f.checks.append(("|P_s| = 3: interactions within the large sub-population dominate and "
                     "exceed those of an exploring swarm, between-population neighbours "
                     f"practically absent (P(0) = {t3.iloc[1]:.3f})",
                     bool(t3.iloc[1] > 0.9 and t3.iloc[3] > exploring)))
    f.checks.append(("more even splits see more between-population neighbours, still few "
                     f"(P(0) = {t22.iloc[1]:.3f} at 22 against {t3.iloc[1]:.3f} at 3)",
                     bool(t22.iloc[1] < t3.iloc[1] and t22.iloc[1] > 0.5)))
    return f


def xchange(store: Store) -> Finding:
    data = exchange_table(store)
    window = data[(data.t >= 1000) & (data.t < 2000)]
    mean = window.groupby(["game", "p_sigma", "p_s", "kind"]).rate.mean().unstack("kind")
    mean = mean.reset_index()
    mean = mean.assign(condition=mean.p_sigma.map(_cond))
    f = Finding(["Mean rates over 1000 to 2000 s (events per second):\n\n" + _markdown(
        mean[["game", "condition", "p_s", "within", "between", "moves"]], 4)])
    f.checks.append(("games within sub-populations outnumber games between them everywhere",
                     bool((mean.within > mean.between).all())))
    for (game, cond), rows in mean.groupby(["game", "condition"]):
        rows = rows.sort_values("p_s")
        f.checks.append((f"{game}, {cond}: game rates grow with P_s",
                         bool(np.all(np.diff(rows.within.to_numpy()) > 0))))
        spread = rows.moves.max() / max(rows.moves.min(), 1e-12)
        f.checks.append((f"{game}, {cond}: robot moves do not depend on P_s (max / min "
                         f"{spread:.2f})", bool(spread < 1.5)))
    top = mean[mean.p_s == mean.p_s.max()]
    f.checks.append((f"at the highest P_s ({top.p_s.max():g}) robots move between the "
                     "populations less often than games are played between them",
                     bool((top.moves < top.between).all())))
    for game, rows in mean.groupby("game"):
        by = rows.groupby("condition").moves.mean()
        if {"strong", "weak"} <= set(by.index):
            f.checks.append((f"{game}: moves more frequent under strong cross-inhibition "
                             f"({by['strong']:.4f} vs {by['weak']:.4f} per s)",
                             bool(by["strong"] > by["weak"])))
    return f


def cat_evo(store: Store) -> Finding:
    evo = evolution_table(store, step=1000.0)
    last = evo[evo.t == evo.t.max()][["r0", "p_s", "runs", "words", "categories"]]
    out = outcome_table(store)
    conv = out.groupby(["r0", "p_s"]).agg(runs=("run_id", "size"),
                                          category_converged=("t_cat_conv", "count"),
                                          word_converged=("t_word_conv", "count"))
    f = Finding(["At t_max (averages over runs; converged runs keep their last state):\n\n"
                 + _markdown(last, 2), _markdown(conv.reset_index(), 0)])
    for r0, rows in conv.groupby(level=0):
        share = rows.word_converged.sum() / rows.runs.sum()
        f.checks.append((f"r0 = {r0:g}: the swarm converges to one category and one word per "
                         f"source ({share:.0%} of runs by t_max)", bool(share > 0.5)))
    return f


def cat_box(store: Store) -> Finding:
    out = outcome_table(store)
    g = out.groupby(["r0", "p_s"]).agg(
        runs=("run_id", "size"), t_cat=("t_cat_conv", "median"), t_word=("t_word_conv", "median"),
        error=("final_position_error", "mean"), radius=("final_radius", "mean"))
    g = g.reset_index()
    g = g.assign(radius_gain=g.radius / g.r0)
    f = Finding([_markdown(g, 3)])
    for r0, rows in g.groupby("r0"):
        rows = rows.sort_values("p_s").dropna(subset=["t_word"])
        if len(rows) >= 2:
            f.checks.append((f"r0 = {r0:g}: word convergence time falls as P_s rises",
                             bool(np.all(np.diff(rows.t_word.to_numpy()) < 0))))
    by_r0 = g.groupby("r0")[["error", "radius_gain"]].mean()
    f.checks.append(("position error grows with r0 "
                     f"({', '.join(f'{e:.3f}' for e in by_r0.error)})",
                     bool(np.all(np.diff(by_r0.error.to_numpy()) > 0))))
    f.checks.append(("final radius grows relatively more for small r0 (radius / r0: "
                     f"{', '.join(f'{v:.2f}' for v in by_r0.radius_gain)})",
                     bool(np.all(np.diff(by_r0.radius_gain.to_numpy()) < 0))))
    return f


@dataclass
class Section:
    figure: str
    images: list[str]
    title: str
    claim: str
    measure: Callable[[Store], Finding]


SECTIONS = [
    Section("nss_end", ["nss_end"], "Foraging: strong and weak cross-inhibition",
            "With strong cross-inhibition the swarm rapidly converges to a consensus on one "
            "source; with weak cross-inhibition the dynamics are much slower and, over the "
            "duration of the experiments, runs stay split between the sources, close to the "
            "diagonal (few uncommitted robots).", nss_end),
    Section("cv", ["cv", "S1_weak", "S1_strong"], "The last two words (Figs. cv, S1)",
            "Classic game: no preferred provenance, a distribution close to uniform over OO, "
            "OX, XO, XX. Spatial game: words matching the selected source are favoured, OO "
            "strongly, XX disfavoured, especially under weak cross-inhibition; OX + XO "
            "(complete naming) in about 40 % of the cases; similar for every P_s.", cv),
    Section("cvSpread", ["cvSpread", "S2_weak", "S2_strong"],
            "Classes against the split of the swarm (Figs. cvSpread, S2)",
            "Classic: the split has little to no impact. Spatial: vocabulary matching when the "
            "swarm has clearly selected one source, completeness (OX, XO) more often when it "
            "still exploits both.", cv_spread),
    Section("disco", ["disco", "S3_weak", "S3_strong"],
            "Origin of the first words (Figs. disco, S3)",
            "Classic: word creation is fast, depends only on P_s, and is mostly by uncommitted "
            "robots. Spatial: creation while uncommitted does not depend on P_s; creation while "
            "committed is higher for small P_s; receiving a word while uncommitted grows with "
            "P_s.", disco),
    Section("neigh", ["neigh"], "Neighbourhoods of locked populations (Fig. neigh)",
            "With a small sub-population, interactions within it dominate and neighbourhoods "
            "are larger than for an exploring swarm; between-population neighbours are "
            "practically absent; they grow as the split evens out but stay few.", neigh),
    Section("xChange", ["xChange", "S4"], "Communication and movement rates (Figs. xChange, S4)",
            "Movements between sub-populations are less frequent than message exchanges, "
            "especially for high P_s; exchange rates grow with P_s and are larger within "
            "populations; movement rates do not depend on P_s and are higher under strong "
            "cross-inhibition.", xchange),
    Section("catEvo", ["catEvo", "S6"], "Category game: words and categories (Figs. catEvo, S6)",
            "Words and categories proliferate, then converge to the minimum: one category per "
            "source and one word per category, for every r0.", cat_evo),
    Section("catBox", ["catBox"], "Category game: convergence and accuracy (Fig. catBox)",
            "Convergence times depend on r0 and fall as P_s rises, more so for large r0; the "
            "position error grows with r0 and P_s; the final radius grows relatively more for "
            "small r0.", cat_box),
]


def write_report(store: Store, out: Path, figures: Path, header: str = "") -> Path:
    """Write REPORT.md into ``out``, with images from ``figures`` (relative paths)."""
    lines = ["# The paper, reproduced", "", header.strip(), "",
             "Each section: the figure drawn from this database, the paper's claim, the "
             "numbers measured here, and, where a claim is crisp enough, whether the numbers "
             "bear it out. Every number below is computed from the database by "
             "`analysis/report.py`.", ""]
    summary = []
    for section in SECTIONS:
        lines += [f"## {section.title}", ""]
        for image in section.images:
            path = figures / f"{image}.png"
            if path.exists():
                lines.append(f"![{image}]({path.relative_to(out).as_posix()})")
        lines += ["", f"**Paper:** {section.claim}", ""]
        try:
            finding = section.measure(store)
        except ValueError as exc:
            lines += [f"*Not measured: {exc}.*", ""]
            continue
        lines += ["**Measured:**", ""]
        for table in finding.tables:
            lines += [table, ""]
        for text, ok in finding.checks:
            mark = "holds" if ok else "does not hold"
            lines.append(f"- {text}: **{mark}**")
            summary.append((section.figure, text, ok))
        lines += [*finding.notes, ""]
    held = sum(ok for *_, ok in summary)
    lines[3:3] = [f"**{held} of {len(summary)} checked claims hold.**", ""]
    path = out / "REPORT.md"
    path.write_text("\n".join(lines) + "\n")
    return path
