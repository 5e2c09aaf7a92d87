"""docs/fidelity.md from the fidelity study's database (``make explore``).

``python -m analysis.fidelity DB SPEC... --doc docs/fidelity.md --figures
docs/figures/fidelity`` reads the studies' tables (``abm explore`` writes them), adds the
topology-to-outcome models, the Kaplan-Meier comparisons and the mean-field comparison,
draws the figures and writes the document. Every number of the document is filled in from
the database here, and every sentence whose direction depends on a result is chosen from
the data, so that regenerating keeps the text true; nothing in it is typed by hand.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import warnings
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pandas as pd

from abm.store import Store
from analysis import explore, meanfield, stats
from analysis.explore import Study

MIN_RUNS = 12  # fewer runs: an effect is reported as not estimable
TITLE = "Which reading of the paper reproduces it: the fidelity study"
PROFILE = Path("configs/profiles/paper_fit.yaml")  # the profile the studies choose
TOPOLOGY_COLUMNS = ["run_id", "modularity", "between_share", "tree_depth", "tree_breadth",
                    "reachability"]


def by_value_then_point(values: pd.Series, points: pd.Series) -> list:
    """The index of ``values`` from the smallest value to the largest, equal values by
    point name. Values are compared at 12 significant digits: two points made of the same
    runs (a factor that is inert there) can differ in the last bits of a sum DuckDB adds in
    another order, and must not trade places from one regeneration of a page to the next."""
    key = pd.DataFrame({"value": [float(f"{v:.12g}") for v in values], "point": points.values},
                       index=values.index)
    return key.sort_values(["value", "point"], kind="mergesort").index.tolist()


# ---------------------------------------------------------------------------------------
# topology to outcome
# ---------------------------------------------------------------------------------------
def topology_runs(db: str | Path, progress: bool = False) -> pd.DataFrame:
    """``analysis.networks.run_topology`` of every finished run with contacts (naming and
    category games), cached in the table ``explore_topology`` (computed once per run)."""
    from tqdm import tqdm

    from analysis.networks import run_topology

    with Store(db, read_only=True) as store:
        have = store.query("SELECT count(*) AS n FROM duckdb_tables() WHERE table_name = "
                           "'explore_topology' AND database_name = current_database()").n[0]
        wanted = store.query("SELECT run_id FROM runs WHERE status = 'ok' AND record_contacts "
                             "AND game_kind <> 'none' ORDER BY run_id").run_id
        done = set(store.query("SELECT run_id FROM explore_topology").run_id) if have else set()
        todo = [r for r in wanted if r not in done]
        rows = []
        for run_id in tqdm(todo, desc="topology", disable=not progress):
            out = run_topology(store, run_id)
            rows.append({k: (math.nan if out.get(k) is None else float(out[k]))
                         if k != "run_id" else run_id for k in TOPOLOGY_COLUMNS})
    if rows:
        frame = pd.DataFrame(rows, columns=TOPOLOGY_COLUMNS)
        with Store(db) as store:
            store.con.register("frame", frame)
            if have:
                store.con.execute("INSERT INTO explore_topology SELECT * FROM frame")
            else:
                store.con.execute("CREATE TABLE explore_topology AS SELECT * FROM frame")
            store.con.unregister("frame")
    with Store(db, read_only=True) as store:
        if not have and not rows:
            return pd.DataFrame(columns=TOPOLOGY_COLUMNS)
        return store.query("""
            SELECT t.*, r.experiment, r.game, r.game_kind, r.p_sigma, r.p_s, r.r0, r.seed,
                   r.converged, r.t_conv, r.t_end, r.w_e, r.w_ox, r.w_xo, r.split_at_conv,
                   r.t_word_conv, r.t_cat_conv, r.final_position_error, r.final_radius,
                   (SELECT s.n_categories_mean FROM snapshots s WHERE s.run_id = r.run_id
                    ORDER BY s.t DESC LIMIT 1) AS categories_per_robot
            FROM explore_topology t JOIN runs r USING (run_id)""")


def _z(x: pd.Series) -> pd.Series:
    sd = x.std()
    return (x - x.mean()) / sd if sd and np.isfinite(sd) and sd > 0 else x * math.nan


def _fit(kind: str, y: pd.Series, x: pd.Series, groups: pd.Series | None = None) -> dict:
    """One effect: logit (odds ratio per SD of x), ols (slope per SD) or cox (hazard ratio
    per SD; y = (duration, observed)), with point fixed effects when ``groups`` is given."""
    import statsmodels.api as sm

    frame = pd.DataFrame({"x": _z(x)})
    if kind == "cox":
        frame["T"], frame["E"] = y[0].to_numpy(), y[1].to_numpy().astype(bool)
    else:
        frame["y"] = y.to_numpy()
    if groups is not None:
        frame = frame.join(pd.get_dummies(groups.astype(str), prefix="g", drop_first=True,
                                          dtype=float).set_index(frame.index))
    frame = frame.dropna()
    out = {"n": len(frame), "estimate": math.nan, "lo": math.nan, "hi": math.nan,
           "p": math.nan}
    if len(frame) < MIN_RUNS or frame.x.std() == 0 or (kind == "cox" and frame.E.sum() < 5):
        return out
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            if kind == "cox":
                from lifelines import CoxPHFitter

                keep = [c for c in frame.columns if frame[c].std() > 0 or c in ("T", "E")]
                cph = CoxPHFitter(penalizer=0.01).fit(frame[keep], "T", "E")
                b, se = float(cph.params_["x"]), float(cph.standard_errors_["x"])
                p = float(cph.summary.loc["x", "p"])
                return {**out, "estimate": math.exp(b), "lo": math.exp(b - 1.96 * se),
                        "hi": math.exp(b + 1.96 * se), "p": p}
            X = sm.add_constant(frame.drop(columns=["y"]), has_constant="add")
            X = X.loc[:, (X.std() > 0) | (X.columns == "const")]
            if kind == "logit":
                if frame.y.nunique() < 2:
                    return out
                res = sm.Logit(frame.y, X).fit(disp=0, method="bfgs", maxiter=200)
                b, (lo, hi) = float(res.params["x"]), res.conf_int().loc["x"]
                return {**out, "estimate": math.exp(b), "lo": math.exp(lo), "hi": math.exp(hi),
                        "p": float(res.pvalues["x"])}
            res = sm.OLS(frame.y, X).fit()
            lo, hi = res.conf_int().loc["x"]
            return {**out, "estimate": float(res.params["x"]), "lo": float(lo), "hi": float(hi),
                    "p": float(res.pvalues["x"])}
    except Exception:  # no convergence (perfect separation, singular design)
        return out


def topology_models(topo: pd.DataFrame, point_of: dict[str, str]) -> pd.DataFrame:
    """Per game, predictor (modularity, between_share) and outcome: the effect per SD of
    the predictor, pooled across the study's points ("across") and with point fixed
    effects ("within")."""
    rows = []
    t = topo.assign(point=topo.experiment.map(point_of))
    t = t[t.point.notna()]
    naming = t[(t.game_kind == "naming")]
    naming = naming.assign(
        complete=((naming.w_ox.fillna(0) + naming.w_xo.fillna(0)) >= 0.5).astype(float)
        .where(naming.converged.fillna(False).astype(bool) & naming.w_e.notna()),
        log_t_conv=np.log10(naming.t_conv.where(naming.converged.fillna(False).astype(bool))))
    category = t[t.game_kind == "category"]
    for game, frame, outcomes in (
            ("naming", naming, (("complete (OX or XO)", "logit", "complete"),
                                ("convergence (hazard)", "cox", None))),
            ("category", category, (("categories per robot", "ols", "categories_per_robot"),
                                    ("position error (m)", "ols", "final_position_error"),
                                    ("word convergence (hazard)", "cox", None)))):
        if frame.empty:
            continue
        for predictor in ("modularity", "between_share"):
            for label, kind, column in outcomes:
                if kind == "cox":
                    done = frame.converged.fillna(False).astype(bool)
                    when = frame.t_conv if game == "naming" else frame.t_word_conv
                    y = (pd.Series(np.where(done, when, frame.t_end), index=frame.index), done)
                else:
                    y = frame[column]
                for scope, groups in (("across", None), ("within", frame.point)):
                    rows.append({"game": game, "predictor": predictor, "outcome": label,
                                 "model": kind, "scope": scope,
                                 **_fit(kind, y, frame[predictor], groups)})
    return pd.DataFrame(rows)


# ---------------------------------------------------------------------------------------
# where the robots are
# ---------------------------------------------------------------------------------------
CROWDING_SQL = """
SELECT r.run_id, r.game, r.p_sigma, r.n_events / r.t_end AS events_per_s,
       avg(s.n_in_nest) AS nest, avg(s.n_in_sources) AS sources
FROM runs r JOIN snapshots s USING (run_id)
WHERE r.run_id IN (SELECT unnest(?)) AND s.t > r.t_warmup AND s.n_in_nest IS NOT NULL
GROUP BY ALL ORDER BY r.run_id
"""
CROWDING = (("nest", "robots in the nest"), ("sources", "robots in the sources"),
            ("events_per_s", "SimPy events per simulated second"))


def crowding_runs(store: Store, ids: dict[str, list[str]]) -> pd.DataFrame:
    """Per finished run of each point: the mean number of robots in the nest and in the
    sources over its snapshots after warm-up, and its SimPy events per simulated second
    (runs whose snapshots predate the occupancy columns are left out)."""
    frames = [store.query(CROWDING_SQL, [run_ids]).assign(point=point)
              for point, run_ids in ids.items() if run_ids]
    if not frames:
        return pd.DataFrame(columns=["point", "run_id", "game", "p_sigma", "events_per_s",
                                     "nest", "sources"])
    runs = pd.concat(frames, ignore_index=True)
    return runs.assign(condition=runs.p_sigma.map(explore.condition_of))


def crowding_section(runs: pd.DataFrame, defaults: set[str]) -> list[str]:
    """Where each point's robots are (means over runs, Student-t intervals), per game and
    condition, and for every other point how it differs from the literal defaults (ratios
    of means over all its runs, Welch intervals on the log scale)."""
    lines = ["## Where the robots are", "",
             "Per run, the mean number of robots inside the nest and inside the sources over "
             "its snapshots after warm-up, and its SimPy events per simulated second (the "
             "engine's work); means over the runs with 95 % Student-t intervals.", ""]
    if runs.empty:
        return lines + ["*No run with occupancy snapshots.*", ""]
    rows = []
    for (point, game, condition), g in runs.groupby(["point", "game", "condition"]):
        rows.append({"point": point, "game": game, "condition": condition, "runs": len(g),
                     **{label: stats.fmt_value(stats.mean(g[col]), 2)
                        for col, label in CROWDING}})
    lines += [_table(pd.DataFrame(rows)), ""]
    base = runs[runs.point.isin(defaults)]
    if base.empty:
        return lines
    for point, g in runs[~runs.point.isin(defaults)].groupby("point"):
        ratios = {col: stats.ratio_of_means(g[col], base[col]) for col, _ in CROWDING}
        parts = [f"{label} x{stats.fmt_value(ratios[col], 2)}" for col, label in CROWDING]
        nest, sources = ratios["nest"], ratios["sources"]
        if nest.defined and sources.defined and nest.lo > 1 and sources.hi < 1:
            reading = ("more of the swarm is in the nest and less in the sources than at the "
                       "literal defaults: the robots crowd at the nest")
        elif nest.defined and sources.defined and (nest.lo > 1 or nest.hi < 1
                                                    or sources.lo > 1 or sources.hi < 1):
            reading = "where the robots are differs from the literal defaults"
        else:
            reading = ("the occupancy of the nest and of the sources is not measurably "
                       "different from the literal defaults")
        lines += [f"- {point} against the literal defaults, over all its runs: "
                  f"{'; '.join(parts)}. So {reading}.", ""]
    return lines


# ---------------------------------------------------------------------------------------
# censored times: Kaplan-Meier and log-rank
# ---------------------------------------------------------------------------------------
def km_comparisons(store: Store, study: Study, ids: dict[str, list[str]]) -> pd.DataFrame:
    """Per point: naming games, the convergence times of strong against weak (log-rank);
    foraging, the decision times of strong against weak; category game, word convergence
    times across r0. Each group's KM median with its censored share."""
    data = explore.study_data(store, study.name)
    rows = []
    for point, run_ids in ids.items():
        runs = data.runs[data.runs.run_id.isin(set(run_ids))]
        groups = []
        for game, g in runs[runs.game_kind == "naming"].groupby("game"):
            done = g.converged.fillna(False).astype(bool).to_numpy()
            groups.append((f"{game}: t_conv strong vs weak", np.where(done, g.t_conv, g.t_end),
                           done, g.p_sigma.map(explore.condition_of).to_numpy()))
        f = data.foraging[data.foraging.run_id.isin(set(run_ids))]
        if len(f):
            done = f.t_96.notna().to_numpy()
            groups.append(("foraging: time to P_O >= 96 % strong vs weak",
                           np.where(done, f.t_96, f.t_end), done,
                           f.p_sigma.map(explore.condition_of).to_numpy()))
        c = runs[runs.game_kind == "category"]
        if len(c):
            done = c.converged.fillna(False).astype(bool).to_numpy()
            groups.append(("category: t_word_conv across r0",
                           np.where(done, c.t_word_conv, c.t_end), done,
                           c.r0.map(lambda r: f"r0={r:g}").to_numpy()))
        for label, d, e, g in groups:
            cells = []
            for level in sorted(set(g)):
                sel = g == level
                s = stats.km_median(d[sel], e[sel])
                cells.append(f"{level} {stats.fmt_time(s)}")
            rows.append({"study": study.name, "point": point, "comparison": label,
                         "groups": "; ".join(cells), "logrank_p": stats.logrank(d, e, g)})
    return pd.DataFrame(rows)


# ---------------------------------------------------------------------------------------
# the mean-field comparison
# ---------------------------------------------------------------------------------------
def meanfield_table(store: Store, study: Study, ids: dict[str, list[str]],
                    observables: pd.DataFrame) -> pd.DataFrame:
    """Per point with foraging runs of both conditions: the measured rates, the rate
    equations' decision times and their ratio, against the simulator's KM medians."""
    rows = []
    obs = observables[observables.study == study.name]
    for point, run_ids in ids.items():
        exp = meanfield.run_exposures(store, run_ids)
        if exp.empty:
            continue
        exp = exp[exp.run_id.isin(store.query(
            "SELECT run_id FROM runs WHERE game_kind = 'none'").run_id)]
        row: dict = {"study": study.name, "point": point}
        times = {}
        for cond, p_sigma in (("strong", explore.STRONG), ("weak", explore.WEAK)):
            e = exp[np.isclose(exp.p_sigma, p_sigma)]
            if e.empty:
                break
            r = meanfield.measured_rates(e)
            rates = meanfield.Rates(r["gamma"][0], r["rho"][0], r["sigma"][0],
                                    float(e.n_robots.iloc[0]))
            for k in ("gamma", "rho", "sigma"):
                row[f"{k}_{cond}"], row[f"{k}_{cond}_lo"], row[f"{k}_{cond}_hi"] = r[k]
            row[f"u_star_{cond}"] = meanfield.symmetric_uncommitted(rates)
            row[f"lambda_{cond}"] = meanfield.instability_rate(rates)
            times[cond] = meanfield.decision_time(rates)
            row[f"T_ode_{cond}"] = times[cond]
            m = obs[(obs.point == point) & (obs.observable == "t_decision_median")
                    & (obs.condition == cond)]
            row[f"T_sim_{cond}"] = float(m.estimate.iloc[0]) if len(m) else math.nan
        else:
            row["ratio_ode"] = times["weak"] / times["strong"]
            row["ratio_lambda"] = row["lambda_strong"] / row["lambda_weak"]
            m = obs[(obs.point == point) & (obs.observable == "t_decision_ratio_weak/strong")]
            if len(m):
                row["ratio_sim"], row["ratio_sim_lo"], row["ratio_sim_hi"] = (
                    float(m.estimate.iloc[0]), float(m.lo.iloc[0]), float(m.hi.iloc[0]))
            row["rho_over_sigma"] = row["rho_strong"] / row["sigma_strong"]
            row["sigma_ratio"] = row["sigma_strong"] / row["sigma_weak"]
            rows.append(row)
    return pd.DataFrame(rows)


# ---------------------------------------------------------------------------------------
# figures
# ---------------------------------------------------------------------------------------
def draw_meanfield(mf: pd.DataFrame, out: Path) -> Path | None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    if mf.empty:
        return None
    fig, axes = plt.subplots(1, 2, figsize=(10, 4))
    ax = axes[0]
    finite = mf[np.isfinite(mf.ratio_sim)]
    cens = mf[~np.isfinite(mf.ratio_sim)]
    ax.errorbar(finite.ratio_ode, finite.ratio_sim,
                yerr=[np.clip(finite.ratio_sim - finite.ratio_sim_lo, 0, None),
                      np.clip(np.where(np.isfinite(finite.ratio_sim_hi), finite.ratio_sim_hi,
                                       finite.ratio_sim) - finite.ratio_sim, 0, None)],
                fmt="o", ms=4, label="simulator (KM medians, bootstrap 95 %)")
    if len(cens):
        top = float(np.nanmax(np.r_[finite.ratio_sim_hi.replace(np.inf, np.nan), 3.0]))
        ax.scatter(cens.ratio_ode, [top] * len(cens), marker="^", color="#d95f02",
                   label="weak median censored at t_max")
    lim = [0, max(7.5, float(np.nanmax(np.r_[mf.ratio_ode, 1.0])) * 1.1)]
    ax.plot(lim, lim, ":", color="grey")
    ax.axhline(7, ls="--", color="grey", lw=0.8)
    ax.set_xlabel("rate equations: T_weak / T_strong")
    ax.set_ylabel("simulator: T_weak / T_strong")
    ax.legend(fontsize=7)
    ax = axes[1]
    x = np.logspace(-2, 2, 200)
    ax.semilogx(x, [meanfield.ratio_for(v) for v in x], color="black",
                label="instability-rate ratio (rho only)")
    ax.scatter(mf.rho_over_sigma, mf.ratio_lambda, s=14, color="#1b6ca8",
               label="study points (measured rates)")
    ax.axhline(7, ls="--", color="grey", lw=0.8)
    ax.set_xlabel("rho / sigma_strong (measured)")
    ax.set_ylabel("lambda_strong / lambda_weak")
    ax.legend(fontsize=7)
    fig.suptitle("Weak over strong decision time: simulator and rate equations", fontsize=9)
    fig.tight_layout()
    out.mkdir(parents=True, exist_ok=True)
    path = out / "meanfield.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def draw_topology(topo: pd.DataFrame, out: Path) -> Path | None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    if topo.empty:
        return None
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.8))
    n = topo[topo.game_kind == "naming"]
    if len(n):
        complete = ((n.w_ox.fillna(0) + n.w_xo.fillna(0)) >= 0.5)
        for flag, colour, label in ((True, "#1b9e77", "complete (OX, XO)"),
                                    (False, "#7570b3", "OO or XX")):
            sel = n[complete == flag]
            axes[0].scatter(sel.modularity, sel.t_conv, s=8, color=colour, label=label,
                            alpha=0.7)
        axes[0].set_xlabel("contact modularity by commitment")
        axes[0].set_ylabel("t_conv (s)")
        axes[0].legend(fontsize=7)
        axes[0].set_title("naming games", fontsize=8)
    c = topo[topo.game_kind == "category"]
    if len(c):
        axes[1].scatter(c.modularity, c.categories_per_robot, s=10, color="#d95f02")
        axes[1].set_xlabel("contact modularity by commitment")
        axes[1].set_ylabel("categories per robot at the end")
        axes[1].set_title("category game", fontsize=8)
    fig.tight_layout()
    out.mkdir(parents=True, exist_ok=True)
    path = out / "topology.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


# ---------------------------------------------------------------------------------------
# the document
# ---------------------------------------------------------------------------------------
def _iv(est: float, lo: float, hi: float, digits: int = 2, pct: bool = False) -> str:
    if est is None or not np.isfinite(est):
        if est is None or np.isnan(est):
            return "not estimable"
        return "censored" + (f" (lower bound {lo:.{digits}f})" if np.isfinite(lo) else "")
    k = 100 if pct else 1
    unit = " %" if pct else ""
    hi_text = "inf" if not np.isfinite(hi) else f"{k * hi:.{digits}f}"
    lo_text = "nan" if not np.isfinite(lo) else f"{k * lo:.{digits}f}"
    return f"{k * est:.{digits}f}{unit} [{lo_text}, {hi_text}]"


def _t(seconds: float) -> str:
    return "censored" if not np.isfinite(seconds) else f"{seconds:.0f}"


def _table(frame: pd.DataFrame) -> str:
    return explore._markdown(frame)


def _rel(path: Path, doc: Path) -> str:
    return Path(os.path.relpath(path, doc.parent)).as_posix()


def _obs(obs: pd.DataFrame, point: str, q: str) -> pd.Series | None:
    sel = obs[(obs.point == point) & (obs.quantity == q)]
    return None if sel.empty else sel.iloc[0]


def best_points(claims: pd.DataFrame) -> pd.DataFrame:
    per = explore.claims_per_point(claims)
    return per.sort_values(["holds", "does not hold", "point"], ascending=[False, True, True],
                           kind="mergesort")


def write_fidelity(db: str | Path, studies: Sequence[Study], doc: Path, figures: Path,
                   command: str = "", progress: bool = False, title: str = TITLE,
                   made_by: str = "make explore", profile: Path | None = PROFILE,
                   crowding: bool = False) -> Path:
    """Write docs/fidelity.md (and its figures) from the study database ``db``; another
    page of the same form takes its ``title``, the make target that writes it
    (``made_by``) and the profile its verdict compares with (None: none, for a study that
    does not choose the profile); ``crowding`` adds where each point's robots are
    (``crowding_section``)."""
    doc, figures = Path(doc), Path(figures)
    topo = topology_runs(db, progress)
    lines = [f"# {title}", "",
             f"Generated by `{made_by}` (`python -m analysis.fidelity`) from the study "
             f"database `{Path(db).name}`. Do not edit by hand: every number below is read "
             "from the database, and every sentence whose direction depends on a result is "
             "chosen by the generator from the data.", ""]
    if command:
        lines += [command, ""]
    lines += ["Observables (`analysis/explore.py`, per point, from its runs only): "
              "`class_OO` ... `class_XX` and `complete_OX+XO`, the class shares of the last two "
              "words among the converged runs with a second-last word (docs/model.md §7.5; "
              "the point's reading of `second_letter_at`); `decided_at_conv`, the share of runs "
              "whose split at convergence is below 0.2 (docs/model.md §13's convention; "
              "`decided_at_conv_0.1`: below 0.1); `split_12000`, foraging-only runs with "
              "P_X / (P_O + P_X) >= 0.2 at 12000 s; `t_decision_median`, the Kaplan-Meier "
              "median time to P_O >= 96 % of N (censored at t_max) and "
              "`t_decision_ratio_weak/strong` the ratio of the two medians; `origin_*` the "
              "final share of robots by first-word origin; `word_converged` and the "
              "`t_*_conv_median` of the category game per r0; `slope_*`, least-squares trends "
              "of the final position error and of final radius / r0 against r0 and "
              "log10 P_s. Intervals: percentile bootstrap over runs (1000 resamples, seeded), "
              "Wilson for shares of runs, Kaplan-Meier (log-log) for censored medians.", ""]
    with Store(db, read_only=True) as store:
        info = store.query("SELECT count(*) AS runs, sum(wall_s) AS wall, "
                           "string_agg(DISTINCT code_version, ', ') AS code FROM runs WHERE "
                           "status = 'ok'").iloc[0]
        lines += [f"The database holds {int(info.runs)} finished runs ({info.wall / 60:.0f} "
                  f"min of simulation summed over the workers), engine {info.code}.", ""]
        lines += sweeps_section(store)
        all_mf, point_of = [], {}
        sections, crowded = [], []
        for study in studies:
            ids = explore.plan_run_ids(store, study)
            pts = explore.stored_points(store, study.name)
            obs = store.query("SELECT * FROM explore_observables WHERE study = ? ORDER BY "
                              "point, observable, game, condition, r0", [study.name])
            obs = obs.assign(quantity=explore.quantity(obs))
            claims = store.query("SELECT * FROM explore_claims WHERE study = ? ORDER BY point, "
                                 "id", [study.name])
            sens = store.query("SELECT * FROM explore_sensitivity WHERE study = ? ORDER BY "
                               "quantity, factor, measure", [study.name])
            _, runs_map, _ = explore.study_plan(study)
            for r in runs_map.itertuples(index=False):
                point_of.setdefault(r.experiment, r.point)
            mf = meanfield_table(store, study, ids, obs)
            km = km_comparisons(store, study, ids)
            all_mf.append(mf)
            sections.append((study, pts, obs, claims, sens, mf, km))
            if crowding:
                defaults = set(pts.point[pts.is_default.astype(bool)])
                crowded.append((crowding_runs(store, ids), defaults))
    for study, pts, obs, claims, sens, _mf, km in sections:
        lines += study_section(study, pts, obs, claims, sens, km, doc, figures)
    for runs, defaults in crowded:
        lines += crowding_section(runs, defaults)
    mf_all = pd.concat(all_mf, ignore_index=True) if all_mf else pd.DataFrame()
    lines += meanfield_section(mf_all, doc, figures)
    lines += topology_section(topo, point_of, doc, figures)
    lines += verdict_section(sections, profile)
    doc.parent.mkdir(parents=True, exist_ok=True)
    doc.write_text("\n".join(lines) + "\n")
    return doc


def sweeps_section(store: Store) -> list[str]:
    """The sweeps that made the runs, with their wall times (``sweep_progress``): the
    study's cost as measured, interrupted sweeps included."""
    sweeps = store.query("SELECT label, total, skipped, done, failed, status, started_at, "
                         "updated_at FROM sweep_progress WHERE label LIKE 'explore %' "
                         "ORDER BY started_at")
    if sweeps.empty:
        return []
    wall = (sweeps.updated_at - sweeps.started_at).dt.total_seconds()
    shown = sweeps.assign(started=sweeps.started_at.dt.strftime("%Y-%m-%d %H:%M"),
                          wall_min=(wall / 60).round(1))
    return ["The sweeps that made them (an interrupted sweep kept its finished runs, and "
            f"its successor skipped them); wall time in all: {wall.sum() / 60:.1f} min:", "",
            _table(shown[["label", "started", "total", "skipped", "done", "failed", "status",
                          "wall_min"]]), ""]


def study_section(study: Study, pts: pd.DataFrame, obs: pd.DataFrame, claims: pd.DataFrame,
                  sens: pd.DataFrame, km: pd.DataFrame, doc: Path, figures: Path) -> list[str]:
    lines = [f"## Study `{study.name}`: {study.description}", ""]
    n_runs = claims.groupby("point").runs.first() if len(claims) else pd.Series(dtype=float)
    lines += [f"Design `{study.design}` over {', '.join(f'`{k}`' for k in study.factors)}; "
              f"{len(pts)} points on the bases {', '.join(b.name for b in study.bases)}, "
              f"{int(n_runs.median()) if len(n_runs) else 0} runs per point (median).", ""]
    figs = [explore.draw_observables(study, pts, obs.drop(columns="quantity"), figures),
            explore.draw_sensitivity(study, sens, figures)]
    for f in figs:
        if f is not None:
            lines += [f"![{f.stem}]({_rel(f, doc)})", ""]
    if len(pts) <= 8 and len(obs):
        present = [q for q in explore.KEY_QUANTITIES if q in set(obs.quantity)]
        if present:
            cells = obs[obs.quantity.isin(present)].assign(
                value=lambda f: [_iv(e, lo, hi, 3 if abs(e if np.isfinite(e) else lo) < 10
                                     else 0)
                                 for e, lo, hi in zip(f.estimate, f.lo, f.hi, strict=True)])
            wide = cells.pivot_table(index="quantity", columns="point", values="value",
                                     aggfunc="first").reindex(present)
            lines += ["### The key observables per point (95 % intervals)", "",
                      _table(wide.reset_index()), ""]
    measure = explore.sensitivity_measure(study)
    top = explore.top_keys(sens, measure, 1)
    if len(top):
        lines += [f"### Which keys move which observables ({measure})", ""]
        present = [q for q in explore.KEY_QUANTITIES if q in set(top.quantity)]
        t = top.set_index("quantity").loc[present].reset_index()
        second = explore.top_keys(sens, measure, 2).groupby("quantity").nth(1).set_index(
            "quantity")
        t = t.assign(second=[f"{second.loc[q, 'factor']} ({second.loc[q, 'value']:.3g})"
                             if q in second.index else "" for q in t.quantity])
        t = t.rename(columns={"factor": "largest", "value": measure})
        lines += [_table(t[["quantity", "largest", measure, "second"]]), ""]
        counts = top[top.quantity.isin(present)].factor.value_counts()
        if len(counts):
            lead = counts.index[0]
            lines += [f"Across the {len(present)} key observables, `{lead}` moves the most of "
                      f"them ({counts.iloc[0]}); "
                      + ", ".join(f"`{f}` leads {c}" for f, c in counts.iloc[1:].items())
                      + ("." if len(counts) > 1 else "no other key leads any."), ""]
    if len(claims):
        per = best_points(claims)
        values = {p: json.loads(j) for p, j in zip(pts.point, pts.factors_json, strict=True)}
        extra = set(pts.point[pts.is_default.astype(bool)])
        per = per.assign(factors=[explore.factor_text(values[p], study) for p in per.point],
                         default=["yes" if p in extra else "" for p in per.point])
        lines += ["### Claims per point (each on its own runs)", "",
                  "Sorted by the number of claims that hold; `default` marks the literal "
                  "defaults.", "",
                  _table(per[["point", "default", "factors", "runs", "holds", "does not hold",
                              "inconclusive", "not measured", "hold"]]), ""]
        if extra:
            d = per[per.point.isin(extra)].iloc[0]
            best = per.iloc[0]
            if best.point in extra or best.holds <= d.holds:
                lines += [f"No point of this study reproduces more claims than the literal "
                          f"defaults ({d.holds} hold at the defaults, {best.holds} at the best "
                          "point).", ""]
            else:
                caveat = "" if study.design == "factorial" else (
                    f" This design screens ({best.runs} runs a point): its claim counts are "
                    "indicative, and the profile is chosen from the factorial studies.")
                lines += [f"The best point, {best.point} ({best.factors}), reproduces "
                          f"{best.holds} claims against {d.holds} at the literal defaults "
                          f"({best['does not hold']} against {d['does not hold']} that do not "
                          f"hold).{caveat}", ""]
        measured = claims[claims.verdict != "not measured"]
        never = sorted(set(measured.id) - set(measured.id[measured.verdict == "holds"]),
                       key=lambda c: int(c[1:]))
        if never:
            lines += ["Claims measured at some point that hold at none:", ""]
            for cid in never:
                g = measured[measured.id == cid]
                fails = g[g.verdict == "does not hold"]
                closest = g.loc[by_value_then_point(g.estimate, g.point)[len(g) // 2]]
                lines.append(f"- **{cid}** ({g.text.iloc[0][:90]}): does not hold at "
                             f"{len(fails)} of {len(g)} points, inconclusive at "
                             f"{(g.verdict == 'inconclusive').sum()}; a typical point "
                             f"({closest.point}) measures {closest.measured}.")
            lines.append("")
    if len(km):
        sig = km[km.logrank_p < 0.05]
        lines += ["### Censored times (Kaplan-Meier medians, log-rank tests)", "",
                  f"{len(sig)} of {len(km)} comparisons differ at the 5 % level (log-rank).",
                  "", "<details><summary>every comparison</summary>", "",
                  _table(km.assign(logrank_p=km.logrank_p.map(
                      lambda p: f"{p:.2g}" if np.isfinite(p) else ""))[
                      ["point", "comparison", "groups", "logrank_p"]]), "", "</details>", ""]
    return lines


def meanfield_section(mf: pd.DataFrame, doc: Path, figures: Path) -> list[str]:
    lines = ["## The mean-field model: weak over strong decision time", "",
             "The rate equations of docs/model.md §4.11 with the discovery, recruitment and "
             "cross-inhibition rates measured from each point's own foraging-only runs "
             "(events over exposures; `analysis/meanfield.py`), integrated with scipy's "
             "LSODA from one robot's worth of asymmetry to P_O >= 96 % of N, against the "
             "simulator's Kaplan-Meier medians of the same times.", ""]
    if mf.empty:
        return lines + ["*No point with foraging runs of both conditions.*", ""]
    fig = draw_meanfield(mf, figures)
    if fig is not None:
        lines += [f"![meanfield]({_rel(fig, doc)})", ""]
    t = mf.assign(
        rates_strong=[f"{g:.2g} / {r:.2g} / {s:.2g}" for g, r, s in
                      zip(mf.gamma_strong, mf.rho_strong, mf.sigma_strong, strict=True)],
        sigma_weak_=[f"{s:.2g}" for s in mf.sigma_weak],
        T_strong=[f"{_t(a)} / {_t(b)}" for a, b in zip(mf.T_sim_strong, mf.T_ode_strong,
                                                        strict=True)],
        T_weak=[f"{_t(a)} / {_t(b)}" for a, b in zip(mf.T_sim_weak, mf.T_ode_weak,
                                                    strict=True)],
        ratio=[f"{_iv(s, lo, hi)} / {o:.2f} / {lam:.2f}" for s, lo, hi, o, lam in
               zip(mf.ratio_sim, mf.ratio_sim_lo, mf.ratio_sim_hi, mf.ratio_ode,
                   mf.ratio_lambda, strict=True)],
        sigma_ratio_=[f"{v:.2f}" for v in mf.sigma_ratio])
    lines += ["Per point: rates per robot-second (gamma / rho / sigma, strong; sigma weak; "
              "nan: no robot ever committed to the second source, so no inhibition), their "
              "ratio sigma strong / weak, decision times (simulator / equations, s) and the "
              "ratio weak/strong (simulator [95 % bootstrap] / equations / instability "
              "rates).", "",
              "<details><summary>every point</summary>", "",
              _table(t[["study", "point", "rates_strong", "sigma_weak_", "sigma_ratio_",
                        "T_strong", "T_weak", "ratio"]].rename(
                  columns={"sigma_weak_": "sigma_weak", "sigma_ratio_": "sigma s/w"})),
              "", "</details>", ""]
    fin = mf[np.isfinite(mf.ratio_sim) & np.isfinite(mf.ratio_ode)]
    if len(fin) >= 3:
        r = float(np.corrcoef(fin.ratio_ode, fin.ratio_sim)[0, 1])
        inside = int(((fin.ratio_sim_lo <= fin.ratio_ode) & (fin.ratio_ode <= fin.ratio_sim_hi)
                      ).sum())
        bias = float(np.median(fin.ratio_ode / fin.ratio_sim))
        lines += [f"Where both ratios are finite ({len(fin)} points), the equations' ratio "
                  f"lies inside the simulator's 95 % interval at {inside}; the two correlate "
                  f"with r = {r:.2f}, and the equations' ratio is "
                  f"{'higher' if bias > 1 else 'lower'} than the simulator's by a median "
                  f"factor {bias if bias > 1 else 1 / bias:.2f}."]
        agree = "track" if r > 0.5 else "do not track"
        lines += [f"The equations {agree} the simulator across the points: "
                  + ("the ratio is set mainly by the uncommitted share at the symmetric "
                     "state, as the equations say." if r > 0.5 else
                     "what sets the simulator's ratio is not captured by the mean-field rates "
                     "(candidates: the noise of 50 robots near the symmetric state, and who "
                     "reads whom in the nest beyond the average rates)."), ""]
    n_cens = int((~np.isfinite(mf.ratio_sim)).sum())
    if n_cens:
        lines += [f"At {n_cens} points the weak median is censored at t_max (more than half "
                  "the weak runs never decide): their ratio is only bounded below.", ""]
    sr = mf.sigma_ratio[np.isfinite(mf.sigma_ratio)]
    if len(sr):
        lo_pt = mf.loc[by_value_then_point(sr, mf.point[sr.index])[0]]
        far = mf[np.isfinite(mf.sigma_ratio) & (mf.sigma_ratio < 3.5)]
        lines += [f"The measured sigma_strong / sigma_weak ranges from {sr.min():.2f} "
                  f"({lo_pt.point}) to {sr.max():.2f} (median {sr.median():.2f}); P_sigma's "
                  "ratio is 7." + (
                      f" It is below 3.5 at {len(far)} point(s) ({', '.join(far.point)}): "
                      "there a committed robot meeting the other population in the nest is "
                      "inhibited almost surely whatever P_sigma (several reads a visit), and "
                      "the two conditions cannot differ by much." if len(far) else ""), ""]
    best = mf.loc[mf.ratio_lambda.idxmax()]
    x5 = meanfield.needed_recruit_over_sigma(5.0)
    lines += [f"The measured rho / sigma_strong spans {mf.rho_over_sigma.min():.2f} to "
              f"{mf.rho_over_sigma.max():.2f} over the points; the largest instability-rate "
              f"ratio, {best.ratio_lambda:.2f}, is at {best.point} (rho / sigma_strong = "
              f"{best.rho_over_sigma:.2f}, u*_strong = {best.u_star_strong:.2f}). With "
              "recruitment only, the ratio is (14 x + 1) / (2 x + 1) for x = rho / "
              f"sigma_strong: it reaches 5 at x = {x5:.2f} and 7 only as x grows without "
              "bound. A reading reaches a ratio near 7 only if uncommitted robots are "
              "recruited (or find a source) much faster than committed robots are inhibited, "
              "so that few robots are uncommitted while the swarm is split: with P_rho = "
              "P_sigma = 0.7 that means uncommitted robots reading committed senders much more "
              "often than committed robots read each other, e.g. uncommitted robots that wait "
              "in the nest, or committed robots that avoid robots of the other source there.",
              ""]
    return lines


def topology_section(topo: pd.DataFrame, point_of: dict[str, str], doc: Path,
                     figures: Path) -> list[str]:
    lines = ["## Topology to outcome", "",
             "Per run with contacts: the contact network's modularity by commitment and its "
             "between-population share (`analysis/networks.py`, at the end of the run), "
             "related to the class of the last two words and the convergence time (naming "
             "games) and to the category game's outcomes. Effects per standard deviation of "
             "the predictor with 95 % intervals: odds ratios (logit), slopes (OLS) and hazard "
             "ratios of convergence (Cox, censored at t_max: > 1 means faster); `across` pools "
             "the points, `within` adds point fixed effects.", ""]
    if topo.empty:
        return lines + ["*No run with contacts.*", ""]
    fig = draw_topology(topo, figures)
    if fig is not None:
        lines += [f"![topology]({_rel(fig, doc)})", ""]
    models = topology_models(topo, point_of)
    if models.empty:
        return lines
    shown = models.assign(effect=[_iv(e, lo, hi, 3) for e, lo, hi in
                                  zip(models.estimate, models.lo, models.hi, strict=True)],
                          p=models.p.map(lambda p: f"{p:.2g}" if np.isfinite(p) else ""))
    lines += [_table(shown[["game", "predictor", "outcome", "model", "scope", "n", "effect",
                            "p"]]), ""]
    m = models[(models.game == "naming") & (models.predictor == "modularity")
               & (models.outcome.str.startswith("complete"))]
    for row in m.itertuples():
        if not np.isfinite(row.lo):
            lines.append(f"- Segregation and completeness ({row.scope}): not estimable "
                         f"(n = {row.n}).")
        elif row.lo > 1:
            lines.append(f"- Segregation predicts completeness ({row.scope}): odds ratio "
                         f"{_iv(row.estimate, row.lo, row.hi, 2)} per SD of modularity, as the "
                         "paper's section 4 argues.")
        elif row.hi < 1:
            lines.append(f"- Segregation predicts the opposite of completeness ({row.scope}): "
                         f"odds ratio {_iv(row.estimate, row.lo, row.hi, 2)} per SD.")
        else:
            lines.append(f"- Segregation does not measurably predict completeness "
                         f"({row.scope}): odds ratio {_iv(row.estimate, row.lo, row.hi, 2)} "
                         f"per SD of modularity (n = {row.n}).")
    m = models[(models.game == "naming") & (models.predictor == "between_share")
               & (models.outcome.str.startswith("complete"))]
    for row in m.itertuples():
        if not np.isfinite(row.lo):
            continue
        what = ("more contact between the populations (less segregation) goes with "
                "completeness, against the paper's argument" if row.lo > 1 else
                "more contact between the populations goes with fewer complete runs, as the "
                "paper's argument expects" if row.hi < 1 else
                "the between-population share of contact does not measurably predict "
                "completeness")
        lines.append(f"- Between-population share ({row.scope}): odds ratio "
                     f"{_iv(row.estimate, row.lo, row.hi, 2)} per SD: {what}.")
    m = models[(models.game == "naming") & (models.outcome.str.startswith("convergence"))]
    for row in m.itertuples():
        if np.isfinite(row.lo) and (row.lo > 1 or row.hi < 1):
            lines.append(f"- Convergence time and {row.predictor} ({row.scope}): hazard ratio "
                         f"{_iv(row.estimate, row.lo, row.hi, 2)} per SD: runs with a larger "
                         f"{row.predictor} converge {'faster' if row.lo > 1 else 'slower'}.")
    return lines + [""]


def suggested_profile(sections) -> dict:
    """The keys of each study's best point that differ from the defaults, for the studies
    whose best point reproduces more claims than their literal-defaults point."""
    from abm.config import load_defaults

    defaults = load_defaults()
    keys: dict = {}
    for study, pts, _obs, claims, _sens, _mf, _km in sections:
        if claims.empty or not pts.is_default.any() or study.design != "factorial":
            continue  # a sampled design screens; the factorial studies test the claims
        per = best_points(claims)
        d = per[per.point.isin(set(pts.point[pts.is_default.astype(bool)]))].iloc[0]
        best = per.iloc[0]
        if best.holds > d.holds:
            values = json.loads(pts.set_index("point").loc[best.point, "factors_json"])
            keys.update({k: v for k, v in values.items() if v != defaults[k]})
    return keys


def profile_lines(sections, profile_path: Path) -> list[str]:
    keys = suggested_profile(sections)
    if not keys:
        return ["No point of any study reproduces more claims than the literal defaults: no "
                "profile is suggested.", ""]
    text = ", ".join(f"`{k}: {v}`" for k, v in keys.items())
    lines = ["The profile is chosen from the factorial studies only (the sampled designs "
             "screen the keys with few seeds per point): the readings whose best point beats "
             f"the literal defaults there, combined: {text}."]
    if profile_path.exists():
        import yaml

        shipped = yaml.safe_load(profile_path.read_text()) or {}
        same = shipped == keys
        lines.append(f"`{profile_path.as_posix()}` holds "
                     + ("exactly these keys." if same else
                        f"other keys ({', '.join(f'{k}: {v}' for k, v in shipped.items())}): "
                        "it no longer matches the study."))
    else:
        lines.append(f"No profile file `{profile_path.as_posix()}` exists.")
    return lines + [""]


def verdict_section(sections, profile: Path | None = PROFILE) -> list[str]:
    lines = ["## Reading", ""]
    for study, pts, _obs, claims, _sens, _mf, _km in sections:
        if claims.empty:
            continue
        per = best_points(claims)
        extra = set(pts.point[pts.is_default.astype(bool)])
        best = per.iloc[0]
        values = json.loads(pts.set_index("point").loc[best.point, "factors_json"])
        d = per[per.point.isin(extra)]
        if len(d):
            d = d.iloc[0]
            gain = int(best.holds - d.holds)
            verdict = (f"reproduces {gain} more claim{'s' if gain != 1 else ''} than the "
                       f"literal defaults ({best.holds} against {d.holds})" if gain > 0 else
                       f"reproduces no more claims than the literal defaults ({d.holds})")
        else:
            verdict = f"reproduces {best.holds} claims"
        lines.append(f"- `{study.name}`: the best point {best.point} "
                     f"({explore.factor_text(values, study)}) {verdict}.")
    return lines + [""] + (profile_lines(sections, profile) if profile is not None else [])


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m analysis.fidelity", description=__doc__.
                                splitlines()[0])
    p.add_argument("db")
    p.add_argument("spec", nargs="+", help="the study specs whose tables the database holds")
    p.add_argument("--doc", default="docs/fidelity.md")
    p.add_argument("--figures", default="docs/figures/fidelity")
    p.add_argument("--command", default="", help="a line on how the study was run")
    p.add_argument("--title", default=TITLE, help="the page's title")
    p.add_argument("--made-by", default="make explore", help="the make target of the page")
    p.add_argument("--crowding", action="store_true",
                   help="add where each point's robots are (nest, sources) and its events")
    p.add_argument("--no-profile", action="store_true",
                   help=f"leave out the comparison with {PROFILE.as_posix()} (a study that "
                        "does not choose the profile)")
    args = p.parse_args(argv)
    studies = [explore.load_study(s) for s in args.spec]
    print(write_fidelity(args.db, studies, Path(args.doc), Path(args.figures), args.command,
                         progress=True, title=args.title, made_by=args.made_by,
                         profile=None if args.no_profile else PROFILE,
                         crowding=args.crowding))
    return 0


if __name__ == "__main__":
    sys.exit(main())
