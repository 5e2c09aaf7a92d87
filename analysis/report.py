"""REPORT.md (``abm paper``) and docs/results.md: what the database measures, and the claims.

Every number is computed here from the database, never typed in. Each section gives the
measured numbers with 95 % intervals (shares: Clopper-Pearson; means: t; pooled rates:
ratio estimator over runs; convergence times: Kaplan-Meier medians, unconverged runs
censored at their end, with the censored count), then the paper's claims of that section
as ``analysis.claims`` evaluates them: holds, does not hold, inconclusive (the data cannot
tell at this sample size) or not measured.

``python -m analysis.report DB --results docs/results.md [--report DIR]`` writes either file
from a database.
"""

from __future__ import annotations

import argparse
import contextlib
import math
import os
import sys
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from abm.store import Store, read_sql_file
from analysis import stats
from analysis.claims import (
    CLAIMS,
    FAILS,
    HOLDS,
    INCONCLUSIVE,
    NOT_MEASURED,
    ClaimData,
    NotMeasuredError,
    evaluate_claims,
    runs_subset,
    summary_counts,
)
from analysis.claims import condition_name as _cond

FORAGING_TIMES = (2000.0, 6000.0, 12000.0)
CLASSES = ("OO", "OX", "XO", "XX")
NEIGH_SPLITS = (3, 22, 25)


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


def _share(x: float, n: float) -> str:
    return stats.fmt_share(stats.share(x, n)) if n else ""


def _mean(values, digits: int = 2) -> str:
    return stats.fmt_value(stats.mean(values), digits)


def _km(times, done, t_max: float | None = None) -> str:
    return stats.fmt_time(stats.km_median(times, done), t_max)


# ---------------------------------------------------------------------------------------
# measured tables, one function per section (each: a list of markdown blocks)
# ---------------------------------------------------------------------------------------
def foraging_tables(data: ClaimData) -> list[str]:
    store = data.store
    times = [t for t in FORAGING_TIMES]
    calib = store.query(read_sql_file("nss_calibration.sql"), {"times": times})
    if calib.empty:
        raise NotMeasuredError("no foraging-only run")
    calib = calib.assign(condition=calib.p_sigma.map(_cond))
    rows = []
    for t in times:
        at = data.foraging_at(t)
        for p, g in sorted(at.groupby("p_sigma"), key=lambda kv: -kv[0]):
            split = float(((g.p_x >= 0.2 * (g.p_o + g.p_x)) & (g.p_o + g.p_x > 0)).sum())
            rows.append({"condition": _cond(p), "t": t, "runs": len(g),
                         "P_O": _mean(g.p_o, 1), "P_X": _mean(g.p_x, 1), "P_U": _mean(g.p_u, 1),
                         "split": _share(split, len(g)),
                         "consensus": _share(float((g.p_o == g.n_robots).sum()), len(g))})
    f = data.foraging
    reach = []
    for p, g in f.groupby("p_sigma"):
        done = g.t_96.notna().to_numpy()
        reach.append({"condition": _cond(p), "runs": len(g),
                      "median time to P_O >= 96 % of N (Kaplan-Meier)":
                      _km(np.where(done, g.t_96, g.t_end), done, float(g.t_end.max()))})
    return [
        "`sql/nss_calibration.sql` (means; split: P_X / (P_O + P_X) >= 0.2; consensus: "
        "P_O = N; the median is over every run, NULL when half or more never reach 96 % "
        "of N):\n\n" + _markdown(calib[["condition", "t", "runs", "p_o", "p_x", "p_u", "split",
                                        "consensus", "median_t_96pct", "censored_96pct"]], 1),
        "With 95 % intervals (means: t; shares: Clopper-Pearson):\n\n"
        + _markdown(pd.DataFrame(rows)),
        _markdown(pd.DataFrame(reach)),
    ]


def _class_cells(frame: pd.DataFrame) -> dict[str, str]:
    c = frame[frame.converged.fillna(False).astype(bool) & frame.w_e.notna()]
    n = float(len(c))
    cells = {f"{k} %": _share(float(c[f"w_{k.lower()}"].sum()), n) for k in CLASSES}
    cells["OX + XO %"] = _share(float(c.w_ox.sum() + c.w_xo.sum()), n)
    cells["classified"] = int(n)
    return cells


def _convergence_cells(g: pd.DataFrame) -> dict[str, str]:
    done = g.converged.fillna(False).astype(bool).to_numpy()
    times = np.where(done, g.t_conv, g.t_end)
    return {"converged": _share(float(done.sum()), len(g)),
            "median t_conv (Kaplan-Meier)": _km(times, done, float(g.t_max.max()))}


def naming_tables(data: ClaimData) -> list[str]:
    runs = data.naming
    if runs.empty:
        raise NotMeasuredError("no classic or spatial run")
    pooled, per = [], []
    for (game, p), g in runs.groupby(["game", "p_sigma"]):
        pooled.append({"game": game, "condition": _cond(p), "runs": len(g), **_class_cells(g),
                       **_convergence_cells(g)})
        for p_s, h in g.groupby("p_s"):
            per.append({"game": game, "condition": _cond(p), "p_s": p_s, "runs": len(h),
                        **_convergence_cells(h), **_class_cells(h)})
    return ["Shares of the classified runs (class weights of docs/model.md §7.5), pooled "
            "over P_s, with 95 % Clopper-Pearson intervals; convergence times are Kaplan-"
            "Meier medians with unconverged runs censored at t_max:\n\n"
            + _markdown(pd.DataFrame(pooled)),
            "Per P_s:\n\n" + _markdown(pd.DataFrame(per))]


def spread_tables(data: ClaimData) -> list[str]:
    runs = data.naming
    c = runs[runs.split_at_conv.notna() & runs.w_e.notna()]
    if c.empty:
        raise NotMeasuredError("no classified run with a split at convergence")
    part = np.where(c.split_at_conv < 0.2, "decided (< 0.2)",
                    np.where(c.split_at_conv >= 0.3, "split (>= 0.3)", "middle"))
    rows = []
    for (game, p, name), g in c.assign(part=part).groupby(["game", "p_sigma", "part"]):
        rows.append({"game": game, "condition": _cond(p), "part": name, **_class_cells(g)})
    strong = runs[np.isclose(runs.p_sigma, 0.7) & runs.split_at_conv.notna()]
    split = [{"game": game, "p_s": p_s, "runs": len(g),
              "split at convergence >= 0.2": _share(float((g.split_at_conv >= 0.2).sum()),
                                                    len(g))}
             for (game, p_s), g in strong.groupby(["game", "p_s"])]
    blocks = ["Class shares against the split at convergence (pooled over P_s):\n\n"
              + _markdown(pd.DataFrame(rows))]
    if split:
        blocks.append("Strong cross-inhibition, runs split at convergence:\n\n"
                      + _markdown(pd.DataFrame(split)))
    return blocks


def origin_tables(data: ClaimData) -> list[str]:
    f = data.origin_fractions()
    if f.empty:
        raise NotMeasuredError("no classic or spatial run")
    rows = []
    for (game, p, p_s), g in f.groupby(["game", "p_sigma", "p_s"]):
        rows.append({"game": game, "condition": _cond(p), "p_s": p_s, "runs": len(g),
                     **{o: _mean(g[o]) for o in ("Cr-Un", "Cr-Co", "Re-Un", "Re-Co")}})
    return ["Share of robots by the origin of their first word at the end of the runs "
            "(mean over runs, 95 % t interval):\n\n" + _markdown(pd.DataFrame(rows))]


def neighbourhood_tables(data: ClaimData) -> list[str]:
    b = data.neighbourhood_blocks
    if b.empty:
        raise NotMeasuredError("no locked-population run with contacts")
    rows = []
    for (locked, p), g in b.groupby(["locked", "locked_p"]):
        if locked == "committed" and p not in NEIGH_SPLITS:
            continue
        rows.append({"population": "all exploring" if locked == "exploring" else f"|P_A| = {p}",
                     "runs": g.run_id.nunique(), "blocks": len(g),
                     "P(no other-population neighbour)":
                     "" if locked == "exploring" else _mean(g.p_no_other, 3),
                     "mean own-population neighbours":
                     "" if locked == "exploring" else _mean(g.mean_same),
                     "mean other-population neighbours":
                     "" if locked == "exploring" else _mean(g.mean_other),
                     "P(>= 5 neighbours)": _mean(g.p_5_or_more, 3)})
    contact = data.between_contacts
    n_blocks = b.block.nunique()
    blocks = [f"Locked populations, per time block of the measurement window ({n_blocks} "
              "blocks per run; means with 95 % t intervals over blocks):\n\n"
              + _markdown(pd.DataFrame(rows))]
    if len(contact):
        share = stats.fmt_share(stats.ratio(contact.nest_seconds, contact.seconds))
        blocks.append("Contact time between robots committed to different sources with a "
                      f"robot of the pair inside the nest when the contact began: {share} "
                      f"({len(contact)} runs).")
    return blocks


def exchange_tables(data: ClaimData) -> list[str]:
    r = data.rates
    r = r[r.seconds > 0]
    if r.empty:
        raise NotMeasuredError("no classic or spatial run lasting past 1000 s")
    rows = []
    for (game, p, p_s), g in r.groupby(["game", "p_sigma", "p_s"]):
        rows.append({"game": game, "condition": _cond(p), "p_s": p_s, "runs": len(g),
                     **{kind: stats.fmt_value(stats.ratio(g[kind], g.seconds), 4)
                        for kind in ("within", "between", "moves")}})
    return ["Rates over 1000 to 2000 s (events per second, pooled over the runs still "
            "running; 95 % ratio-estimator intervals over runs):\n\n"
            + _markdown(pd.DataFrame(rows))]


def category_tables(data: ClaimData) -> list[str]:
    c = data.category
    if c.empty:
        raise NotMeasuredError("no category-game run")
    curves = data.category_curves
    last = curves[curves.t == curves.groupby("run_id").t.transform("max")]
    rows = []
    for (r0, p_s), g in c.groupby(["r0", "p_s"]):
        t_max = float(g.t_max.max())
        cat_t, cat_done = np.where(g.t_cat_conv.notna(), g.t_cat_conv, g.t_end), \
            g.t_cat_conv.notna().to_numpy()
        word_t, word_done = np.where(g.t_word_conv.notna(), g.t_word_conv, g.t_end), \
            g.t_word_conv.notna().to_numpy()
        end = last[last.run_id.isin(g.run_id)]
        rows.append({
            "r0": r0, "p_s": p_s, "runs": len(g),
            "category conv.": _share(float(cat_done.sum()), len(g)),
            "word conv.": _share(float(word_done.sum()), len(g)),
            "median t_cat (Kaplan-Meier)": _km(cat_t, cat_done, t_max),
            "median t_word (Kaplan-Meier)": _km(word_t, word_done, t_max),
            "words at the end": _mean(end.words, 1),
            "categories per robot at the end": _mean(end.categories),
            "position error (m)": _mean(g.final_position_error, 3),
            "final radius (m)": _mean(g.final_radius, 3),
            "radius / r0": _mean(g.final_radius / g.r0),
        })
    return ["Per r0 and P_s (shares: Clopper-Pearson; times: Kaplan-Meier medians with the "
            "unconverged runs censored at t_max; means: t intervals):\n\n"
            + _markdown(pd.DataFrame(rows))]


# ---------------------------------------------------------------------------------------
# sections
# ---------------------------------------------------------------------------------------
@dataclass
class Section:
    figure: str
    images: list[str]
    title: str
    claim: str
    tables: Callable[[ClaimData], list[str]]
    claims: tuple[str, ...]


SECTIONS = [
    Section("nss_end", ["nss_end"], "Foraging: strong and weak cross-inhibition",
            "With strong cross-inhibition the swarm rapidly converges to a consensus on one "
            "source; with weak cross-inhibition the dynamics are much slower and, over the "
            "duration of the experiments, runs stay split between the sources, close to the "
            "diagonal (few uncommitted robots).", foraging_tables, ("C1", "C2", "C3")),
    Section("cv", ["cv", "S1_weak", "S1_strong"], "The last two words (Figs. cv, S1)",
            "Classic game: no preferred provenance, a distribution close to uniform over OO, "
            "OX, XO, XX. Spatial game: words matching the selected source are favoured, OO "
            "strongly, XX disfavoured, especially under weak cross-inhibition; OX + XO "
            "(complete naming) in about 40 % of the cases; similar for every P_s.", naming_tables,
            ("C5", "C6", "C7", "C8", "C9", "C10", "C11", "C15")),
    Section("cvSpread", ["cvSpread", "S2_weak", "S2_strong"],
            "Classes against the split of the swarm (Figs. cvSpread, S2)",
            "Classic: the split has little to no impact. Spatial: vocabulary matching when the "
            "swarm has clearly selected one source, completeness (OX, XO) more often when it "
            "still exploits both; runs still split at convergence are very rare under strong "
            "cross-inhibition except at high P_s.", spread_tables, ("C4", "C12", "C13", "C14")),
    Section("disco", ["disco", "S3_weak", "S3_strong"],
            "Origin of the first words (Figs. disco, S3)",
            "Classic: word creation is fast, depends only on P_s, and is mostly by uncommitted "
            "robots. Spatial: creation while uncommitted does not depend on P_s; creation while "
            "committed is higher for small P_s; receiving a word while uncommitted grows with "
            "P_s. Strong cross-inhibition looks like weak.", origin_tables,
            ("C16", "C17", "C18", "C19")),
    Section("neigh", ["neigh"], "Neighbourhoods of locked populations (Fig. neigh)",
            "With a small sub-population, interactions within it dominate and neighbourhoods "
            "are larger than for an exploring swarm; between-population neighbours are "
            "practically absent; they grow as the split evens out but stay few, and happen in "
            "the nest.", neighbourhood_tables, ("C20", "C21", "C22", "C23")),
    Section("xChange", ["xChange", "S4"], "Communication and movement rates (Figs. xChange, S4)",
            "Movements between sub-populations are less frequent than message exchanges, "
            "especially for high P_s; exchange rates grow with P_s and are larger within "
            "populations; movement rates do not depend on P_s and are higher under strong "
            "cross-inhibition; the classic game is similar.", exchange_tables,
            ("C24", "C25", "C26", "C27", "C28")),
    Section("catEvo", ["catEvo", "S6", "catBox"], "Category game (Figs. catEvo, S6, catBox)",
            "Words and categories proliferate, then converge to the minimum: one category per "
            "source and one word per category, for every r0. Convergence times depend on r0 "
            "and fall as P_s rises, more so for large r0; the position error grows with r0 and "
            "P_s; the final radius grows relatively more for small r0.", category_tables,
            ("C29", "C30", "C31", "C32", "C33", "C34", "C35", "C36", "C37", "C38")),
]


def claim_line(row: pd.Series) -> str:
    """``- **C1**: text — measured ... — **holds**`` (and the parts, indented)."""
    measured = row.measured if row.measured else row.detail
    line = f"- **{row.id}**: {row.text} — measured {measured} — **{row.verdict}**"
    if row.measured:
        line += f"\n  - {row.detail}"
    return line


def summary_line(claims: pd.DataFrame) -> str:
    c = summary_counts(claims)
    return (f"**Of {len(claims)} claims: {c[HOLDS]} hold, {c[FAILS]} do not hold, "
            f"{c[INCONCLUSIVE]} are inconclusive at this sample size, {c[NOT_MEASURED]} are "
            "not measured.** Verdicts come from simultaneous 95 % intervals, never from point "
            "estimates; each claim's rule is in `analysis/claims.py`.")


def _section_tables(section: Section, data: ClaimData) -> list[str]:
    try:
        return section.tables(data)
    except (NotMeasuredError, ValueError) as exc:
        return [f"*Not measured: {exc}.*"]


def profiles_side_by_side(claims: pd.DataFrame, profile: str,
                          others: dict[str, Path]) -> list[str]:
    """REPORT.md's section comparing the claims' verdicts of this database (made under
    ``profile``) with those of the other profiles' databases (name -> path)."""
    tables = {profile: claims}
    for name, db in sorted(others.items()):
        try:
            with Store(db, read_only=True) as other:
                tables[name] = evaluate_claims(other).set_index("id", drop=False)
        except Exception as exc:  # a database being written, or of another schema
            tables[name] = None
            print(f"{db}: not compared: {exc}")
    names = list(tables)
    lines = ["## Profiles side by side", "",
             "The same claims evaluated on the paper's runs made under each profile "
             "(configs/profiles/; `default` is the literal model). Each cell: the verdict and "
             "the deciding number with its simultaneous interval.", ""]
    counts = []
    for name in names:
        t = tables[name]
        counts.append("not readable" if t is None else
                      ", ".join(f"{v} {k}" for k, v in summary_counts(t).items()))
    lines += ["| profile | database | claims |", "|---|---|---|"]
    for name, c in zip(names, counts, strict=True):
        where = "this report" if name == profile else f"`{others[name]}`"
        lines.append(f"| `{name}` | {where} | {c} |")
    lines += ["", "| claim | " + " | ".join(f"`{n}`" for n in names) + " |",
              "|---|" + "---|" * len(names)]
    for cid in claims.index:
        cells = []
        for name in names:
            t = tables[name]
            if t is None or cid not in t.index:
                cells.append("")
                continue
            row = t.loc[cid]
            number = "" if math.isnan(row.estimate) else (
                f" {stats.fmt_value(stats.Interval(row.estimate, row.lo, row.hi, row.n), 3)}")
            cells.append(f"**{row.verdict}**{number}")
        lines.append(f"| {cid} | " + " | ".join(cells) + " |")
    return lines + [""]


@contextlib.contextmanager
def _claim_data(store: Store, runs_filter_sql: str | None, data: ClaimData | None):
    """The tables of the claims: ``data`` when given (read from all of ``store``'s runs,
    shared by the pages of one database), else new ones on the runs the filter keeps."""
    if data is None:
        with runs_subset(store, runs_filter_sql):
            yield ClaimData(store)
        return
    if runs_filter_sql or data.store is not store:
        raise ValueError("shared claim data reads all the runs of its own store")
    yield data


def write_report(store: Store, out: Path, figures: Path, header: str = "",
                 runs_filter_sql: str | None = None, others: dict[str, Path] | None = None,
                 profile: str = "default", data: ClaimData | None = None) -> Path:
    """Write REPORT.md into ``out``, with images from ``figures`` (relative paths); with
    ``others`` (profile name -> database), a section of the claims under each profile;
    with ``data``, the claims and tables already read from ``store`` (``write_results``
    can share them)."""
    with _claim_data(store, runs_filter_sql, data) as data:
        claims = data.claims.set_index("id", drop=False)
        lines = ["# The paper, reproduced", "", header.strip(), "", summary_line(claims), "",
                 "Each section: the figure drawn from this database, the paper's claim, the "
                 "numbers measured here with their intervals, and the claims of "
                 "docs/model.md §13 with their verdicts. Every number below is computed from "
                 "the database by `analysis/report.py` and `analysis/claims.py`.", ""]
        for section in SECTIONS:
            lines += [f"## {section.title}", ""]
            for image in section.images:
                path = figures / f"{image}.png"
                if path.exists():
                    rel = Path(os.path.relpath(path, out)).as_posix()
                    lines.append(f"![{image}]({rel})")
            lines += ["", f"**Paper:** {section.claim}", "", "**Measured:**", ""]
            for table in _section_tables(section, data):
                lines += [table, ""]
            lines += ["**Claims:**", ""]
            lines += [claim_line(claims.loc[c]) for c in section.claims if c in claims.index]
            lines.append("")
        if others:
            lines += profiles_side_by_side(claims, profile, others)
    path = out / "REPORT.md"
    path.write_text("\n".join(lines) + "\n")
    return path


def claims_table(claims: pd.DataFrame) -> str:
    table = claims.assign(
        interval=[stats.fmt_value(stats.Interval(e, lo, hi, n), 3) if not math.isnan(e) else ""
                  for e, lo, hi, n in zip(claims.estimate, claims.lo, claims.hi, claims.n,
                                          strict=True)])
    table = table.assign(measured=table.measured.where(table.measured != "", table.detail))
    return _markdown(table[["id", "group", "text", "measured", "verdict"]])


OTHER_STUDIES = (
    ("results.md", "make paper", "the paper's experiments under the default profile, the "
     "literal model"),
    ("results_paper_fit.md", "make paper PROFILE=paper_fit", "the paper's experiments under "
     "the paper_fit profile (configs/profiles/)"),
    ("fidelity.md", "make explore", "which reading of the paper reproduces which claim: "
     "mechanism options, sensitivity, the mean-field model, topology to outcome"),
    ("results_avoidance.md", "make avoidance", "collision avoidance on and off: which "
     "claims, decision times and contact networks it moves"),
    ("results_scale.md", "make scale-study", "the naming games at N = 50 to 5000 on the "
     "scaled and on the similar arena: convergence time and games against N with their "
     "exponents, classes against N, the spatial game's bias at each N"),
    ("results_environment.md", "make environment", "sources that vanish, appear and "
     "deplete; lost messages, failed robots, missed entries"),
    ("results_beyond.md", "make beyond-language", "frequency-biased speaking and quorum "
     "sensing against the plain naming game"),
    ("performance.md", "make bench, make bench-scale", "the engine's cost and its scaling"),
)


def _other_studies(path: Path, quoted: str | None = None) -> list[str]:
    """Links to the other generated pages beside the results file ``path`` (each from its
    own database and make target), those that exist; ``quoted``: the section above that
    copies one of them."""
    found = [s for s in OTHER_STUDIES if s[0] != path.name and (path.parent / s[0]).is_file()]
    if not found:
        return []
    but = f" (but for {quoted})" if quoted else ""
    lines = ["", "## The other studies", "",
             "Each page is generated from its own database by its make target; their numbers "
             f"are not repeated here{but}.", ""]
    lines += [f"- [{name}]({name}) (`{target}`): {what}." for name, target, what in found]
    return lines


def write_results(store: Store, path: Path, runs_filter_sql: str | None = None,
                  profile: str | None = None, data: ClaimData | None = None) -> Path:
    """Write docs/results.md: the measured results per section and the claims table, every
    number from ``store`` (whose runs were made under ``profile``, None: the default);
    ``data`` as for ``write_report``."""
    with _claim_data(store, runs_filter_sql, data) as data:
        claims = data.claims
        info = store.query("SELECT count(*) AS runs, count(DISTINCT experiment) AS experiments, "
                           "string_agg(DISTINCT code_version, ', ') AS code FROM runs "
                           "WHERE status = 'ok'").iloc[0]
        named = f" with profile `{profile}` (configs/profiles/)" if profile else ""
        lines = ["# Results" + (f" (profile `{profile}`)" if profile else ""), "",
                 f"Generated by `python -m analysis.report DB --results {Path(path).name}` "
                 "(and at the end of `abm paper`) from the database `" + store.path.name +
                 f"`{named}: "
                 f"{info.runs} finished runs of {info.experiments} experiments, engine "
                 f"{info.code}. Do not edit by hand: every number below comes from the "
                 "database.", "", summary_line(claims), ""]
        titles = {"nss_end": "Foraging calibration (docs/model.md §4.10)",
                  "cv": "Naming games: classes of the last two words (§7)",
                  "cvSpread": "Naming games: classes against the split at convergence (§7.6)",
                  "disco": "Naming games: first-word origins (§5.5)",
                  "neigh": "Topology: neighbourhoods of locked populations (§8.2)",
                  "xChange": "Topology: communication and movement rates (§8.3)",
                  "catEvo": "Category game: outcomes (§9)"}
        for section in SECTIONS:
            lines += [f"## {titles[section.figure]}", ""]
            for table in _section_tables(section, data):
                lines += [table, ""]
    lines += ["## Claims (docs/model.md §13)", "", claims_table(claims), ""]
    lines += ["### Parts of each claim", ""]
    lines += [f"- **{row.id}** ({row.verdict}): {row.detail}" for row in claims.itertuples()]
    path = Path(path)
    scale_page, section = path.parent / "results_scale.md", []
    if profile is None and scale_page.is_file():  # the scale study ran the default model
        from analysis.scale import at_scale_section

        section = at_scale_section(scale_page.read_text(), path.parent)
        lines += ["", *section[:-1]] if section else []  # (the next section opens blank)
    lines += _other_studies(path, "the scale study's short reading above" if section else None)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("\n".join(lines) + "\n")
    return path


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m analysis.report",
                                description="docs/results.md and REPORT.md from a database")
    p.add_argument("db")
    p.add_argument("--results", help="write the results file (e.g. docs/results.md)")
    p.add_argument("--report", help="write REPORT.md into this folder")
    p.add_argument("--figures", help="folder of the figures for REPORT.md (default REPORT/figures)")
    p.add_argument("--filter", help="SQL condition on the runs table (e.g. \"seed < 10\")")
    p.add_argument("--claims", action="store_true", help="print the claims table")
    p.add_argument("--profile", help="the profile the database's runs were made under "
                   "(named in the results file)")
    args = p.parse_args(argv)
    if not (args.results or args.report or args.claims):
        p.error("give --results, --report or --claims")
    with Store(args.db, read_only=True) as store:
        if args.results:
            print(write_results(store, Path(args.results), args.filter, args.profile))
        if args.report:
            out = Path(args.report)
            out.mkdir(parents=True, exist_ok=True)
            figures = Path(args.figures) if args.figures else out / "figures"
            print(write_report(store, out, figures, runs_filter_sql=args.filter))
        if args.claims:
            table = evaluate_claims(store, args.filter)
            print(table[["id", "verdict", "measured"]].to_string(index=False))
    return 0


if __name__ == "__main__":
    sys.exit(main())


__all__ = ["CLAIMS", "SECTIONS", "write_report", "write_results", "main"]
