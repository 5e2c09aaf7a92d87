"""Environments that change, robots and channels that fail (docs/model.md §16): what the
experiments of ``configs/environment/`` measure, their figures, and the generated
``docs/results_environment.md`` (``make environment``).

Every number comes from the database: run ``python -m analysis.environment DB --results
docs/results_environment.md --figures docs/figures/environment``.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from abm.store import Store
from analysis import stats
from analysis.figures.style import CLASS_COLOURS, save, setup

SOURCE_COLOURS = {"A": "#1b9e77", "B": "#d95f02", "C": "#7570b3"}


# ---------------------------------------------------------------------------------------
# reading
# ---------------------------------------------------------------------------------------
def runs_of(store: Store, experiment: str) -> pd.DataFrame:
    return store.query("SELECT * FROM runs WHERE status = 'ok' AND experiment = ? "
                       "ORDER BY run_id", [experiment])


def snapshots_of(store: Store, experiment: str) -> pd.DataFrame:
    return store.query("SELECT s.* FROM snapshots s JOIN runs r USING (run_id) "
                       "WHERE r.status = 'ok' AND r.experiment = ? ORDER BY s.run_id, s.t",
                       [experiment])


def event_time(run: pd.Series, action: str) -> float:
    """The time of the run's first source event of ``action``."""
    events = json.loads(run.source_events) if isinstance(run.source_events, str) else []
    return next(e["t"] for e in events if e["action"] == action)


def category_holders(store: Store, experiment: str, source: str,
                     times: list[float]) -> pd.DataFrame:
    """Per run and time: how many robots hold at least one category associated with
    ``source``, replayed from the ``categories`` events (a category lives from its
    creation to its absorption or its robot's failure; a merge may change its source)."""
    ev = store.query(
        "SELECT c.run_id, c.t, c.robot, c.category, c.event, c.source FROM categories c "
        "JOIN runs r USING (run_id) WHERE r.status = 'ok' AND r.experiment = ? "
        "ORDER BY c.run_id, c.t", [experiment])
    rows = []
    for run_id, g in ev.groupby("run_id", sort=True):
        state: dict[int, tuple[int, str]] = {}  # category -> (robot, source)
        events = list(g.itertuples())
        k = 0
        for t in sorted(times):
            while k < len(events) and events[k].t <= t:
                e = events[k]
                if e.event in ("absorbed", "dropped"):
                    state.pop(e.category, None)
                else:
                    state[e.category] = (e.robot, e.source)
                k += 1
            holders = {robot for robot, s in state.values() if s == source}
            rows.append({"run_id": run_id, "t": t, "holders": len(holders)})
    return pd.DataFrame(rows, columns=["run_id", "t", "holders"])


def _share(x: float, n: float) -> str:
    return stats.fmt_share(stats.wilson(x, n))


def _md(df: pd.DataFrame) -> str:
    head = "| " + " | ".join(df.columns) + " |"
    rule = "|" + "|".join("---" for _ in df.columns) + "|"
    body = ["| " + " | ".join(str(v) for v in row) + " |"
            for row in df.itertuples(index=False)]
    return "\n".join([head, rule, *body])


# ---------------------------------------------------------------------------------------
# experiment 1: a source vanishes
# ---------------------------------------------------------------------------------------
def _forgetting(runs: pd.DataFrame, snap: pd.DataFrame, t1: float) -> tuple[list, list, int]:
    """Per run named B at ``t1``: the time from ``t1`` until no word of B is left
    (censored at the run's end); and how many runs named B at ``t1``."""
    durations, observed, named = [], [], 0
    for run in runs.itertuples():
        s = snap[snap.run_id == run.run_id]
        at = s[s.t <= t1].iloc[-1]
        if at.n_words_b == 0:
            continue
        named += 1
        after = s[(s.t >= t1) & (s.n_words_b == 0)]
        if len(after):
            durations.append(float(after.t.iloc[0] - t1))
            observed.append(True)
        else:
            durations.append(float(run.t_end - t1))
            observed.append(False)
    return durations, observed, named


def removal(store: Store) -> tuple[str, pd.DataFrame]:
    """Naming games: among the runs whose vocabulary names B when B vanishes, the time
    until no word of B is left (Kaplan-Meier, censored at t_max), against the same seeds
    with B kept (log-rank test); category game: robots keeping a category of B."""
    runs = runs_of(store, "env_removal")
    control = runs_of(store, "env_removal_control")
    snap = pd.concat([snapshots_of(store, "env_removal"),
                      snapshots_of(store, "env_removal_control")], ignore_index=True)
    if runs.empty:
        return "*Not measured: no run of `configs/environment/removal.yaml`.*", pd.DataFrame()
    t1 = event_time(runs.iloc[0], "remove")
    rows, curves = [], []
    for game, g in runs.groupby("game", sort=True):
        durations = {}
        for label, frame in (("B removed", g), ("B kept (control)", control[control.game == game])):
            if frame.empty:
                continue
            d, e, named = _forgetting(frame, snap, t1)
            durations[label] = (d, e)
            km = stats.km_median(d, e)
            rows.append({"game": game, "runs": len(frame), "B": label,
                         "B named at t1": _share(named, len(frame)),
                         "of these, B forgotten by t_max": _share(int(np.sum(e)), named),
                         "time to forget B after t1 (Kaplan-Meier median)": stats.fmt_time(km)})
            s = snap[snap.run_id.isin(frame.run_id)]
            curves.append(s.assign(game=game, B=label, since=s.t - t1))
        if len(durations) == 2:
            (d1, e1), (d2, e2) = durations.values()
            p = stats.logrank(np.r_[d1, d2], np.r_[e1, e2], np.r_[np.zeros(len(d1)),
                                                                  np.ones(len(d2))])
            rows[-1]["log-rank p (removed vs kept)"] = f"{p:.2g}"
            rows[-2]["log-rank p (removed vs kept)"] = ""
    table = pd.DataFrame(rows).fillna("")
    text = ["Naming games (`configs/environment/removal.yaml`, weak cross-inhibition, "
            f"P_s = {runs.p_s.iloc[0]:g}): source B vanishes at t1 = {t1:g} s; the control "
            "(`removal_control.yaml`) keeps B, same seeds. Times count from t1, over the runs "
            "whose vocabulary still names B at t1.", "", _md(table), ""]
    cat_runs = runs_of(store, "env_removal_category")
    text = ["Naming games (`configs/environment/removal.yaml`): source B vanishes at "
            f"{event_time(runs.iloc[0], 'remove'):g} s under weak cross-inhibition.", "",
            _md(table), ""]
    if len(cat_runs):
        t1 = event_time(cat_runs.iloc[0], "remove")
        t_end = float(cat_runs.t_max.iloc[0])
        held = category_holders(store, "env_removal_category", "B",
                                [t1 - 1e-6, t1 + 2000.0, t_end])
        n = int(cat_runs.n_robots.iloc[0])
        per = held.pivot(index="run_id", columns="t", values="holders")
        before, later, end = (per[c] for c in per.columns)
        cat_table = pd.DataFrame([{
            "runs": len(cat_runs),
            "robots with a category of B, just before": stats.fmt_value(
                stats.mean(before / n * 100), 0) + " %",
            "2000 s later": stats.fmt_value(stats.mean(later / n * 100), 0) + " %",
            "at t_max": stats.fmt_value(stats.mean(end / n * 100), 0) + " %",
            "runs keeping B's category in every robot at t_max": _share(
                int((end == n).sum()), len(cat_runs))}])
        text += [f"Category game (`removal_category.yaml`): B vanishes at {t1:g} s, runs end "
                 f"at {t_end:g} s (means over runs, 95 % t intervals).", "",
                 _md(cat_table), ""]
    return "\n".join(text), pd.concat(curves, ignore_index=True)


# ---------------------------------------------------------------------------------------
# experiment 2: a source appears
# ---------------------------------------------------------------------------------------
def appearance(store: Store) -> str:
    """Is the new source C discovered, named (a word or category of C) and kept?"""
    rows = []
    for experiment in ("env_appearance", "env_appearance_category"):
        runs = runs_of(store, experiment)
        if runs.empty:
            continue
        t2 = event_time(runs.iloc[0], "add")
        ids = runs.run_id.tolist()
        found = store.query(
            "SELECT DISTINCT run_id FROM commitment_events WHERE new_state = 'C' AND "
            "cause = 'discovery' AND run_id IN (SELECT unnest(?))", [ids]).run_id
        named = store.query("SELECT DISTINCT run_id FROM words WHERE source = 'C' AND "
                            "run_id IN (SELECT unnest(?))", [ids]).run_id
        for game, g in runs.groupby("game", sort=True):
            n = len(g)
            if game == "category":
                held = category_holders(store, experiment, "C", [float(g.t_max.iloc[0])])
                kept = int((held.set_index("run_id").holders.reindex(g.run_id)
                            .fillna(0) > 0).sum())
            else:
                last = store.query(
                    "SELECT run_id, arg_max(n_words_by_source, t) AS w FROM snapshots "
                    "WHERE run_id IN (SELECT unnest(?)) GROUP BY run_id", [g.run_id.tolist()])
                kept = int(sum(len(w) > 2 and w[2] > 0 for w in last.w))
            exploited = store.query(
                "SELECT count(*) AS n FROM (SELECT run_id, arg_max(n_by_source, t) AS c "
                "FROM snapshots WHERE run_id IN (SELECT unnest(?)) GROUP BY run_id) "
                "WHERE c[3] > 0", [g.run_id.tolist()]).n[0]
            rows.append({"game": game, "runs": n,
                         "C discovered": _share(int(g.run_id.isin(found).sum()), n),
                         "C named (a word or category of C)": _share(
                             int(g.run_id.isin(named).sum()), n),
                         "C named at t_max": _share(kept, n),
                         "C exploited at t_max": _share(int(exploited), n)})
    if not rows:
        return "*Not measured: no run of `configs/environment/appearance*.yaml`.*"
    return "\n".join([
        f"A third source C appears at (0, 2.5) at {t2:g} s (`appearance.yaml`: naming games, "
        "weak cross-inhibition; `appearance_category.yaml`: the category game).", "",
        _md(pd.DataFrame(rows)), ""])


# ---------------------------------------------------------------------------------------
# experiment 3: depletion and regrowth
# ---------------------------------------------------------------------------------------
def _regime(difference: pd.Series, margin: float) -> np.ndarray:
    """+1 / -1 where one side leads by ``margin`` or more, 0 where neither does."""
    d = difference.to_numpy(dtype=float)
    return np.where(d >= margin, 1, np.where(d <= -margin, -1, 0))


def depletion(store: Store) -> tuple[str, pd.DataFrame]:
    """Does the vocabulary follow the source the swarm exploits? Per run, the share of
    snapshot time after warm-up during which the source most robots' words name (holders
    of A words against holders of B words) is the selected source."""
    runs = runs_of(store, "env_depletion")
    snap = snapshots_of(store, "env_depletion")
    if runs.empty:
        return "*Not measured: no run of `configs/environment/depletion.yaml`.*", snap
    margin = 0.1 * float(runs.n_robots.iloc[0])
    abandoned = store.query(
        "SELECT run_id, count(*) AS n FROM commitment_events WHERE cause = 'depletion' "
        "AND run_id IN (SELECT unnest(?)) GROUP BY run_id", [runs.run_id.tolist()]
    ).set_index("run_id").n.reindex(runs.run_id).fillna(0)
    rows = []
    for run in runs.itertuples():
        s = snap[(snap.run_id == run.run_id) & (snap.t > run.t_warmup)]
        selected = _regime(s.n_a - s.n_b, margin)
        named = _regime(s.n_pwa - s.n_pwb, margin)
        decided = (selected != 0) & (named != 0)
        regimes = selected[selected != 0]
        rows.append({"agree": float((selected == named)[decided].mean())
                     if decided.any() else math.nan,
                     "switches": int((np.diff(regimes) != 0).sum())})
    per = pd.DataFrame(rows)
    table = pd.DataFrame([{
        "runs": len(per),
        "robots abandoning an empty source, per run": stats.fmt_value(
            stats.mean(abandoned.to_numpy()), 0),
        "switches of the exploited source per run": stats.fmt_value(
            stats.mean(per.switches), 1),
        "runs with at least one switch": _share(int((per.switches > 0).sum()), len(per)),
        "time the vocabulary names the exploited source": stats.fmt_value(
            stats.mean(per.agree * 100), 0) + " %",
    }])
    text = ("Sources hold " f"{runs.source_capacity.iloc[0]:g} units and regain "
            f"{runs.source_regrowth.iloc[0]:g} per second (`depletion.yaml`, spatial game, "
            "strong cross-inhibition). A source is exploited when it has at least "
            f"{margin:g} committed robots more than the other; the vocabulary names it when "
            f"at least {margin:g} more robots hold a word of it than of the other. A "
            "vocabulary blind to the exploited source would name it about half the time "
            "when the swarm spends equal time at both.\n\n" + _md(table) + "\n")
    return text, snap


# ---------------------------------------------------------------------------------------
# robustness: one factor at a time
# ---------------------------------------------------------------------------------------
FACTORS = (("env_robustness", "message_loss"), ("env_failures", "failure_fraction"),
           ("env_noise", "area_detection_noise"))


def robustness(store: Store) -> pd.DataFrame:
    """Per factor and level: the foraging decision (consensus of the working robots by
    t_max, Kaplan-Meier time to 96 % of them on one source), the language's convergence,
    and the OO share of the last two words, each with its 95 % interval. Level 0 of every
    factor is the message_loss = 0 condition."""
    rows = []
    base = runs_of(store, "env_robustness")
    for experiment, factor in FACTORS:
        runs = runs_of(store, experiment)
        if factor != "message_loss":
            runs = pd.concat([base[base.message_loss == 0.0], runs], ignore_index=True)
        if runs.empty:
            continue
        ids = runs.run_id.tolist()
        snap = store.query("SELECT run_id, t, n_a, n_b, n_u, n_failed FROM snapshots "
                           "WHERE run_id IN (SELECT unnest(?)) ORDER BY run_id, t", [ids])
        snap = snap.assign(working=snap.n_a + snap.n_b + snap.n_u)
        snap = snap.assign(decided=np.maximum(snap.n_a, snap.n_b) >= 0.96 * snap.working)
        first = snap[snap.decided].groupby("run_id").t.min()
        for level, g in runs.groupby(factor, sort=True):
            t_end = g.set_index("run_id").t_end
            hit = first.reindex(g.run_id)
            km_dec = stats.km_median(hit.fillna(t_end).to_numpy(), hit.notna().to_numpy())
            km_conv = stats.km_median(g.t_conv.fillna(g.t_end).to_numpy(),
                                      g.converged.fillna(False).to_numpy(dtype=bool))
            classified = g.w_oo.notna().sum()
            rows.append({
                "factor": factor, "level": float(level), "runs": len(g),
                "decided_est": km_dec.median.estimate,
                "decision time": stats.fmt_time(km_dec, float(g.t_max.iloc[0])),
                "converged": _share(int(g.converged.sum()), len(g)),
                "conv_est": km_conv.median.estimate,
                "convergence time": stats.fmt_time(km_conv, float(g.t_max.iloc[0])),
                "oo": stats.wilson(float(g.w_oo.sum()), float(classified)),
                "OO share": _share(float(g.w_oo.sum()), float(classified)),
            })
    return pd.DataFrame(rows)


# ---------------------------------------------------------------------------------------
# figures
# ---------------------------------------------------------------------------------------
def removal_figure(curves: pd.DataFrame, out: Path) -> list[Path]:
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.6), sharex=True)
    for (game, label), g in curves.groupby(["game", "B"]):
        mean = g.groupby("since")[["n_pwb", "n_b"]].mean()
        ls = "-" if label == "B removed" else ":"
        axes[0].plot(mean.index, mean.n_pwb, ls=ls, label=f"{game}, {label}")
        axes[1].plot(mean.index, mean.n_b, ls=ls, label=f"{game}, {label}")
    for ax in axes:
        ax.axvline(0.0, color="k", lw=0.8)
        ax.set_xlabel("time since B vanished (s)")
        ax.legend(fontsize=7)
    axes[0].set_ylabel("robots holding a word of B (mean)")
    axes[1].set_ylabel("robots committed to B (mean)")
    fig.suptitle("Source B vanishes: vocabulary and populations")
    return save(fig, out, "removal")


def depletion_figure(snap: pd.DataFrame, out: Path) -> list[Path]:
    run_id = snap.run_id.iloc[0]
    s = snap[snap.run_id == run_id]
    fig, axes = plt.subplots(3, 1, figsize=(9, 6.5), sharex=True)
    axes[0].plot(s.t, s.n_a, color=SOURCE_COLOURS["A"], label="committed to A")
    axes[0].plot(s.t, s.n_b, color=SOURCE_COLOURS["B"], label="committed to B")
    stock = np.array([list(v) for v in s.stock_by_source])
    axes[1].plot(s.t, stock[:, 0], color=SOURCE_COLOURS["A"], label="units in A")
    axes[1].plot(s.t, stock[:, 1], color=SOURCE_COLOURS["B"], label="units in B")
    axes[2].plot(s.t, s.n_pwa, color=SOURCE_COLOURS["A"], label="robots with a word of A")
    axes[2].plot(s.t, s.n_pwb, color=SOURCE_COLOURS["B"], label="robots with a word of B")
    for ax in axes:
        ax.legend(fontsize=7, loc="upper right")
    axes[2].set_xlabel("time (s)")
    fig.suptitle(f"Depleting sources, one run ({run_id}): exploitation, stock, vocabulary")
    return save(fig, out, "depletion")


def robustness_figure(table: pd.DataFrame, out: Path) -> list[Path]:
    fig, axes = plt.subplots(1, 3, figsize=(12, 3.4))
    for factor, g in table.groupby("factor", sort=False):
        axes[0].plot(g.level, g.decided_est, "o-", label=factor)
        axes[1].plot(g.level, g.conv_est, "o-", label=factor)
        est = [iv.estimate * 100 for iv in g.oo]
        err = [[100 * (iv.estimate - iv.lo) for iv in g.oo],
               [100 * (iv.hi - iv.estimate) for iv in g.oo]]
        axes[2].errorbar(g.level, est, yerr=err, fmt="o-", capsize=3, label=factor)
    axes[0].set_ylabel("median time to decision (s)")
    axes[1].set_ylabel("median convergence time (s)")
    axes[2].set_ylabel("OO share of the last two words (%)")
    axes[2].axhline(25, color=CLASS_COLOURS["OO"], lw=0.6, ls=":")
    for ax in axes:
        ax.set_xlabel("level of the factor")
        ax.legend(fontsize=7)
    fig.suptitle("Degradation: lost messages, failed robots, missed source entries "
                 "(Kaplan-Meier medians; inf not drawn)")
    return save(fig, out, "robustness")


# ---------------------------------------------------------------------------------------
def write(store: Store, path: Path, figures: Path) -> Path:
    """Write ``docs/results_environment.md`` and its figures from ``store``."""
    setup()
    figures.mkdir(parents=True, exist_ok=True)
    rel = Path("figures") / figures.name if figures.parent == path.parent / "figures" \
        else figures
    removal_text, curves = removal(store)
    depletion_text, snap = depletion(store)
    table = robustness(store)
    drawn = []
    if not curves.empty:
        drawn += removal_figure(curves, figures)
    if not snap.empty:
        drawn += depletion_figure(snap, figures)
    if not table.empty:
        drawn += robustness_figure(table, figures)
    info = store.query("SELECT count(*) AS n, string_agg(DISTINCT code_version, ', ') AS code "
                       "FROM runs WHERE status = 'ok'").iloc[0]
    lines = [
        "# Results: environments that change, robots and channels that fail", "",
        "Generated by `make environment` (`python -m analysis.environment`) from the database "
        f"`{store.path.name}` ({info.n} finished runs, engine {info.code}); the rules are "
        "docs/model.md §16. Do not edit by hand. Shares carry 95 % Wilson intervals, times "
        "are Kaplan-Meier medians with their intervals and the number of runs censored at "
        "t_max.", "",
        "## 1. A source vanishes", "", removal_text,
        f"![removal]({rel.as_posix()}/removal.png)", "",
        "## 2. A source appears", "", appearance(store), "",
        "## 3. Sources that deplete and regrow", "", depletion_text,
        f"![depletion]({rel.as_posix()}/depletion.png)", "",
        "## 4. Lost messages, failed robots, missed source entries", "",
        "One factor at a time (`robustness*.yaml`: spatial game, strong cross-inhibition, "
        "P_s = 0.001, 8000 s without stop at convergence; failures at 2000 s). The decision "
        "is 96 % of the working robots on one source.", "",
    ]
    if not table.empty:
        shown = table.drop(columns=["decided_est", "conv_est", "oo"])
        lines += [_md(shown), "", f"![robustness]({rel.as_posix()}/robustness.png)", ""]
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("\n".join(lines) + "\n")
    for p in drawn:
        print(p)
    return path


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m analysis.environment",
                                     description=__doc__.splitlines()[0])
    parser.add_argument("db")
    parser.add_argument("--results", default="docs/results_environment.md")
    parser.add_argument("--figures", default="docs/figures/environment")
    args = parser.parse_args(argv)
    with Store(args.db, read_only=True) as store:
        print(write(store, Path(args.results), Path(args.figures)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
