"""The paper's claims (docs/model.md §13, C1 to C38), evaluated from a database.

``evaluate_claims(store)`` returns one row per claim: its ID, group, text, the measured
number that decides it with its interval, the number of units behind it (runs, or time
blocks for neighbourhoods), a verdict and the detail of every part. It takes a filter on
the runs (``runs_filter_sql``, a SQL condition on the ``runs`` table, or ``run_ids``) so
that a sensitivity study can evaluate the claims on any subset of a database.

Verdicts. The thresholds of docs/model.md §13 stand in for the paper's words; they are
tested as hypotheses with intervals, never on point estimates:

- a part "x > c" **holds** when its interval lies above c, **does not hold** when it lies
  below c, and is **inconclusive** otherwise; "x within [a, b]" holds when the interval
  lies inside, does not hold when it lies wholly outside;
- a claim holds when every part holds, does not hold when some part does not hold, is
  inconclusive otherwise; it is **not measured** when the runs it needs are absent;
- the intervals of a claim's k parts are simultaneous 95 % intervals (Bonferroni: each at
  level 1 - 0.05 / k), so that a claim of many parts does not fail by chance in one;
- chi-square gates (C5, C12) use a fixed 1 %: a rejection makes the claim inconclusive
  unless some interval already shows it does not hold.

A claim's rule is in its function's docstring (one line each, ``RULES`` collects them).
Methods are in ``analysis.stats``. Units are runs, except for the neighbourhood claims
C20 to C22, whose units are 10 time blocks of each run's measurement window (a robot's
loop between nest and source takes about a minute, so blocks of a few hundred seconds
are close to independent; two runs per condition alone could tell nothing).
"""

from __future__ import annotations

import contextlib
import itertools
import math
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
import pandas as pd

from abm.store import Store, read_sql_file
from analysis import stats
from analysis.stats import Interval

HOLDS, FAILS, INCONCLUSIVE, NOT_MEASURED = ("holds", "does not hold", "inconclusive",
                                            "not measured")
VERDICTS = (HOLDS, FAILS, INCONCLUSIVE, NOT_MEASURED)
ALPHA = 0.05
CHI2_GATE = 0.01
PAPER_P_S = (0.0003, 0.0006, 0.001, 0.002)
STRONG, WEAK = 0.7, 0.1
DECIDED_BELOW, SPLIT_FROM = 0.2, 0.3     # docs/model.md §13 conventions
RATE_WINDOW = (1000.0, 2000.0)           # §8.3 rates (C24 to C28)
ORIGIN_TIMES = (1000.0, 2000.0, 4000.0)  # C19
NEIGH_BLOCKS = 10
COLUMNS = ["id", "group", "text", "estimate", "lo", "hi", "n", "verdict", "measured",
           "detail"]


class NotMeasuredError(Exception):
    """The database lacks the runs a claim needs (the message says which)."""


# ---------------------------------------------------------------------------------------
# parts and verdicts
# ---------------------------------------------------------------------------------------
@dataclass
class Part:
    """One tested statement of a claim, evaluated."""

    label: str
    iv: Interval
    verdict: str
    rule: str
    kind: str = "share"   # share | value | ratio | time | p

    def measured(self) -> str:
        iv = self.iv
        if self.kind == "p":
            return f"p = {iv.estimate:.3g}"
        if self.kind == "share":
            text = stats.fmt_share(iv, 1 if iv.n >= 200 else 0)
        elif self.kind == "time":
            text = stats.fmt_value(iv, 0) + " s"
        elif self.kind == "ratio":
            text = stats.fmt_value(iv, 2)
        else:
            text = stats.fmt_value(iv, 3)
        return f"{text} (n = {iv.n:g})" if text else f"not estimable (n = {iv.n:g})"

    def text(self) -> str:
        return f"{self.label} {self.measured()}, {self.rule}: {self.verdict}"


@dataclass
class Check:
    """A part to evaluate at the claim's simultaneous level."""

    label: str
    rule: str
    compute: Callable[[float], Interval | tuple[Interval, str]]  # (interval[, verdict])
    test: Callable[[Interval], str] | None = None
    kind: str = "share"

    def run(self, level: float) -> Part:
        out = self.compute(level)
        iv, verdict = out if isinstance(out, tuple) else (out, self.test(out))
        return Part(self.label, iv, verdict, self.rule, self.kind)


def above(c: float) -> Callable[[Interval], str]:
    def test(iv: Interval) -> str:
        if not iv.defined:
            return INCONCLUSIVE
        return HOLDS if iv.lo > c else FAILS if iv.hi < c else INCONCLUSIVE
    return test


def below(c: float) -> Callable[[Interval], str]:
    def test(iv: Interval) -> str:
        if not iv.defined:
            return INCONCLUSIVE
        return HOLDS if iv.hi < c else FAILS if iv.lo > c else INCONCLUSIVE
    return test


def within(a: float, b: float) -> Callable[[Interval], str]:
    def test(iv: Interval) -> str:
        if not iv.defined:
            return INCONCLUSIVE
        if a <= iv.lo and iv.hi <= b:
            return HOLDS
        return FAILS if iv.hi < a or iv.lo > b else INCONCLUSIVE
    return test


def gate(p_min: float) -> Callable[[Interval], str]:
    """A test that must not reject (p >= p_min) for the claim to hold."""
    def test(iv: Interval) -> str:
        if math.isnan(iv.estimate):
            return INCONCLUSIVE
        return HOLDS if iv.estimate >= p_min else INCONCLUSIVE
    return test


def fixed(verdict: str) -> Callable[[Interval], str]:
    return lambda iv: verdict


def combine(verdicts: Sequence[str]) -> str:
    if not verdicts:
        return NOT_MEASURED
    if FAILS in verdicts:
        return FAILS
    if NOT_MEASURED in verdicts:
        return NOT_MEASURED
    if INCONCLUSIVE in verdicts:
        return INCONCLUSIVE
    return HOLDS


def _share_check(label: str, x: float, n: float, test, rule: str) -> Check:
    return Check(label, rule, lambda level: stats.share(x, n, level), test)


def _missing(label: str, why: str) -> Check:
    return Check(label, why, lambda level: stats.UNDEFINED, fixed(NOT_MEASURED))


# ---------------------------------------------------------------------------------------
# the data, read once per evaluation (from the runs the filter keeps)
# ---------------------------------------------------------------------------------------
@contextlib.contextmanager
def runs_subset(store: Store, runs_filter_sql: str | None = None,
                run_ids: Sequence[str] | None = None) -> Iterator[Store]:
    """Within this block every query of ``store`` sees only the runs the filter keeps: a
    temporary table ``runs`` shadows the database's (every query of sql/ selects its runs
    from ``runs``)."""
    conditions = []
    if runs_filter_sql:
        conditions.append(f"({runs_filter_sql})")
    if run_ids is not None:
        quoted = ", ".join("'" + str(r).replace("'", "''") + "'" for r in run_ids)
        conditions.append(f"run_id IN ({quoted})" if quoted else "FALSE")
    if not conditions:
        yield store
        return
    db = store.query("SELECT current_database() AS d").d[0]
    store.con.execute("DROP TABLE IF EXISTS temp.runs")
    store.con.execute(f'CREATE TEMP TABLE runs AS SELECT * FROM "{db}".main.runs '
                      f"WHERE {' AND '.join(conditions)}")
    try:
        yield store
    finally:
        store.con.execute("DROP TABLE IF EXISTS temp.runs")


_BLOCKS_CACHE: dict[tuple, pd.DataFrame] = {}


def _blocks_query(store: Store, t_from: float, t_to: float) -> pd.DataFrame:
    """sql/neighbourhood_blocks.sql (heavy: a sweep over every contact), once per database
    state, subset of runs and window (the report and docs/results.md both need it)."""
    path = store.path.resolve()
    runs = tuple(store.query("SELECT count(*) AS n, coalesce(sum(hash(run_id)), 0) AS h "
                             "FROM runs").iloc[0])
    key = (str(path), path.stat().st_mtime_ns, runs, t_from, t_to)
    if key not in _BLOCKS_CACHE:
        _BLOCKS_CACHE.clear()
        _BLOCKS_CACHE[key] = store.query(read_sql_file("neighbourhood_blocks.sql"),
                                         {"t_from": t_from, "t_to": t_to,
                                          "blocks": NEIGH_BLOCKS})
    return _BLOCKS_CACHE[key].copy()


def condition_name(p_sigma: float) -> str:
    return {STRONG: "strong", WEAK: "weak"}.get(round(float(p_sigma), 6), f"P_sigma={p_sigma:g}")


class ClaimData:
    """The tables the claims read, each queried once (lazily)."""

    def __init__(self, store: Store) -> None:
        self.store = store

    def q(self, sql: str, params: dict | None = None) -> pd.DataFrame:
        return self.store.query(sql, params)

    @cached_property
    def claims(self) -> pd.DataFrame:
        """Every claim on these tables (``evaluate``), evaluated once: REPORT.md and
        docs/results.md of one database share them."""
        return evaluate(self)

    @cached_property
    def runs(self) -> pd.DataFrame:
        return self.q("SELECT run_id, experiment, seed, game, game_kind, p_sigma, p_s, r0, "
                      "locked, locked_p, n_robots, t_max, t_end, converged, t_conv, w_e, "
                      "w_oo, w_ox, w_xo, w_xx, split_at_conv, t_cat_conv, t_word_conv, "
                      "final_position_error, final_radius, n_words_created, "
                      "record_contacts FROM runs WHERE status = 'ok'")

    # foraging -----------------------------------------------------------------------
    @cached_property
    def foraging(self) -> pd.DataFrame:
        """Per foraging-only run: the time P_O first reached 96 % of N (NULL: never)."""
        return self.q("""
            SELECT r.run_id, r.p_sigma, r.n_robots, r.t_end,
                   min(s.t) FILTER (WHERE greatest(s.n_a, s.n_b) >= 0.96 * r.n_robots)
                       AS t_96
            FROM snapshots s JOIN runs r USING (run_id)
            WHERE r.status = 'ok' AND r.game_kind = 'none' AND r.locked = 'none'
            GROUP BY ALL""")

    def foraging_at(self, t: float) -> pd.DataFrame:
        """Per foraging-only run lasting to ``t``: P_O, P_X, P_U at ``t``."""
        return self.q("""
            SELECT r.run_id, r.p_sigma, r.n_robots, greatest(s.n_a, s.n_b) AS p_o,
                   least(s.n_a, s.n_b) AS p_x, s.n_u AS p_u
            FROM snapshots s JOIN runs r USING (run_id)
            WHERE r.status = 'ok' AND r.game_kind = 'none' AND r.locked = 'none'
              AND s.t = $t""", {"t": float(t)})

    # naming games ---------------------------------------------------------------------
    @cached_property
    def naming(self) -> pd.DataFrame:
        r = self.runs
        return r[r.game_kind == "naming"]

    @cached_property
    def first_words(self) -> pd.DataFrame:
        return self.q("""
            SELECT f.run_id, f.t, f.origin || '-' || f.state AS origin
            FROM first_words f JOIN runs r USING (run_id)
            WHERE r.status = 'ok' AND r.game_kind = 'naming'""")

    def origin_fractions(self, t: float | None = None) -> pd.DataFrame:
        """Per naming run: the fraction of robots whose first word (by ``t``, default the
        end of the run) has each origin; one column per origin."""
        fw = self.first_words
        if t is not None:
            fw = fw[fw.t <= t]
        counts = fw.groupby(["run_id", "origin"]).size().unstack(fill_value=0)
        counts = counts.reindex(columns=["Cr-Un", "Cr-Co", "Re-Un", "Re-Co"], fill_value=0)
        runs = self.naming.set_index("run_id")
        counts = counts.reindex(runs.index, fill_value=0)
        frac = counts.div(runs.n_robots, axis=0)
        return frac.join(runs[["game", "p_sigma", "p_s"]]).reset_index()

    @cached_property
    def rates(self) -> pd.DataFrame:
        """Per naming run: games within / between the committed populations and moves in
        the §8.3 window, and the seconds the run spent in it."""
        t0, t1 = RATE_WINDOW
        return self.q("""
            WITH cond AS (
                SELECT run_id, game, p_sigma, p_s, t_end FROM runs
                WHERE status = 'ok' AND game_kind = 'naming'
            ), played AS (
                SELECT g.run_id,
                       count(*) FILTER (WHERE g.speaker_state = g.hearer_state) AS within,
                       count(*) FILTER (WHERE g.speaker_state <> g.hearer_state) AS between
                FROM games g JOIN cond USING (run_id)
                WHERE g.t >= $t0 AND g.t < $t1
                  AND g.speaker_state <> 'U' AND g.hearer_state <> 'U'
                GROUP BY g.run_id
            ), committed AS (
                SELECT e.run_id, e.t, e.new_state,
                       lag(e.new_state) OVER (PARTITION BY e.run_id, e.robot ORDER BY e.t)
                           AS previous
                FROM commitment_events e JOIN cond USING (run_id)
                WHERE e.new_state <> 'U'
            ), moved AS (
                SELECT run_id, count(*) AS moves FROM committed
                WHERE previous IS NOT NULL AND previous <> new_state AND t >= $t0 AND t < $t1
                GROUP BY run_id
            )
            SELECT c.run_id, c.game, c.p_sigma, c.p_s,
                   greatest(least(c.t_end, $t1) - $t0, 0) AS seconds,
                   coalesce(p.within, 0) AS within, coalesce(p.between, 0) AS between,
                   coalesce(m.moves, 0) AS moves
            FROM cond c LEFT JOIN played p USING (run_id) LEFT JOIN moved m USING (run_id)
            """, {"t0": t0, "t1": t1})

    # topology -------------------------------------------------------------------------
    @cached_property
    def neighbourhood_blocks(self) -> pd.DataFrame:
        """Per locked run and time block: P(all >= 5), P(other = 0), mean own and other
        neighbours (sql/neighbourhood_blocks.sql)."""
        t_to = self.q("SELECT min(t_end) AS t FROM runs WHERE status = 'ok' AND "
                      "record_contacts AND locked <> 'none'").t[0]
        if t_to is None or pd.isna(t_to):
            return pd.DataFrame()
        t_from = min(1000.0, float(t_to) / 2)
        data = _blocks_query(self.store, t_from, float(t_to))
        if data.empty:
            return data

        kind, n, p = data.kind, data.n, data.probability
        parts = pd.DataFrame({  # each row's share of the four sums (a sum per group)
            "p_5_or_more": p.where((kind == "all") & (n >= 5), 0.0),
            "p_no_other": p.where((kind == "other") & (n == 0), 0.0),
            "mean_same": (n * p).where(kind == "same", 0.0),
            "mean_other": (n * p).where(kind == "other", 0.0),
        })
        keys = ["run_id", "locked", "locked_p", "visit", "block"]
        return parts.groupby([data[k] for k in keys]).sum().reset_index()

    @cached_property
    def between_contacts(self) -> pd.DataFrame:
        """Per run with contacts: seconds of contact between robots committed to different
        sources, in all and with a robot inside the nest at the contact's start (the
        contacts table records where each robot was when the contact began), from the
        window the neighbourhoods use on (1000 s, or half the run if shorter: after the
        warm-up's dense start and the first loops)."""
        return self.q("""
            SELECT c.run_id, sum(c.t_end - c.t_start) AS seconds,
                   coalesce(sum(c.t_end - c.t_start) FILTER (WHERE c.in_nest_i OR c.in_nest_j),
                            0) AS nest_seconds
            FROM contacts c JOIN runs r USING (run_id)
            WHERE r.status = 'ok' AND c.state_i <> 'U' AND c.state_j <> 'U'
              AND c.state_i <> c.state_j AND c.t_start >= least(1000.0, r.t_end / 2)
            GROUP BY c.run_id""")

    # category game --------------------------------------------------------------------
    @cached_property
    def category(self) -> pd.DataFrame:
        r = self.runs
        r = r[r.game_kind == "category"].copy()
        created = self.q("""
            SELECT c.run_id, count(*) AS categories_created
            FROM categories c JOIN runs r USING (run_id)
            WHERE r.status = 'ok' AND c.event IN ('created', 'created_heard')
            GROUP BY c.run_id""")
        r = r.merge(created, on="run_id", how="left")
        r["categories_created"] = r.categories_created.fillna(0)
        return r

    @cached_property
    def category_curves(self) -> pd.DataFrame:
        """Per category run: distinct words and categories per robot every 200 s, a run
        that stopped keeping its last state (as sql/category_evolution.sql)."""
        return self.q(read_sql_file("category_runs_over_time.sql"), {"step": 200.0})

    @cached_property
    def category_events(self) -> pd.DataFrame:
        return self.q("""
            SELECT c.run_id, c.t, c.robot, c.category, c.event, c.source
            FROM categories c JOIN runs r USING (run_id)
            WHERE r.status = 'ok' AND r.game_kind = 'category' AND r.t_cat_conv IS NOT NULL
            ORDER BY c.run_id, c.t""")


# ---------------------------------------------------------------------------------------
# helpers
# ---------------------------------------------------------------------------------------
def _need(frame: pd.DataFrame, what: str) -> pd.DataFrame:
    if frame is None or frame.empty:
        raise NotMeasuredError(f"needs {what}")
    return frame


def _cond(frame: pd.DataFrame, p_sigma: float) -> pd.DataFrame:
    return frame[np.isclose(frame.p_sigma, p_sigma)]


def _conditions(frame: pd.DataFrame) -> list[float]:
    present = sorted({round(float(p), 6) for p in frame.p_sigma}, reverse=True)
    return [p for p in present if p in (STRONG, WEAK)] or present


def _classes(frame: pd.DataFrame) -> tuple[dict[str, float], float]:
    """Class weights (docs/model.md §7.5) of the classified runs, and their number."""
    c = frame[frame.converged.fillna(False).astype(bool) & frame.w_e.notna()]
    w = {k: float(c[f"w_{k.lower()}"].sum()) for k in ("OO", "OX", "XO", "XX")}
    return w, float(len(c))


def _split_runs(frame: pd.DataFrame) -> tuple[pd.DataFrame, pd.DataFrame]:
    c = frame[frame.split_at_conv.notna() & frame.w_e.notna()]
    return c[c.split_at_conv < DECIDED_BELOW], c[c.split_at_conv >= SPLIT_FROM]


def _p_s_values(frame: pd.DataFrame) -> list[float]:
    return sorted({float(p) for p in frame.p_s})


def _game(data: ClaimData, game: str) -> pd.DataFrame:
    return _need(data.naming[data.naming.game == game], f"{game}-game runs")


# ---------------------------------------------------------------------------------------
# §13.1 foraging
# ---------------------------------------------------------------------------------------
def c1(d: ClaimData) -> list[Check]:
    """foraging, strong: the share at consensus (P_O = N) at 12000 s above 50 % (Clopper-
    Pearson), and the Kaplan-Meier median time to P_O >= 96 % of N below 9000 s (three
    quarters of 12000 s: "well below")."""
    at = _need(_cond(d.foraging_at(12000.0), STRONG),
               "foraging-only strong runs lasting 12000 s")
    consensus = float((at.p_o == at.n_robots).sum())
    f = _cond(d.foraging, STRONG)
    done = f.t_96.notna()
    times = np.where(done, f.t_96, f.t_end)
    return [
        _share_check("strong: runs at consensus at 12000 s", consensus, len(at), above(0.5),
                     "> 50 %"),
        Check("strong: median time to P_O >= 96 % of N", "< 9000 s",
              lambda level: stats.km_median(times, done, level).median, below(9000.0), "time"),
    ]


def c2(d: ClaimData) -> list[Check]:
    """foraging, weak, 6000 s: the share of split runs (P_X / (P_O + P_X) >= 0.2) above
    50 % (Clopper-Pearson), and the mean P_U below 10 % of N (t interval)."""
    at = _need(_cond(d.foraging_at(6000.0), WEAK), "foraging-only weak runs lasting 6000 s")
    split = float(((at.p_x >= 0.2 * (at.p_o + at.p_x)) & (at.p_o + at.p_x > 0)).sum())
    n_robots = float(at.n_robots.iloc[0])
    return [
        _share_check("weak: split runs at 6000 s", split, len(at), above(0.5), "> 50 %"),
        Check("weak: mean P_U at 6000 s", f"< {0.1 * n_robots:g} (10 % of N)",
              lambda level: stats.mean(at.p_u, level), below(0.1 * n_robots), "value"),
    ]


def c3(d: ClaimData) -> list[Check]:
    """foraging, weak: the split share falls from 2000 to 6000 and from 6000 to 12000 s
    (Newcombe interval of each difference below 0; the same runs at both times, so the
    independent-sample interval is conservative) and mean P_O grows (paired t interval of
    the per-run change above 0)."""
    frames = {t: _cond(d.foraging_at(t), WEAK) for t in (2000.0, 6000.0, 12000.0)}
    _need(frames[12000.0], "foraging-only weak runs lasting 12000 s")
    checks = []
    for t0, t1 in ((2000.0, 6000.0), (6000.0, 12000.0)):
        a, b = frames[t0], frames[t1]
        both = a.merge(b, on="run_id", suffixes=("_0", "_1"))

        def is_split(f: pd.DataFrame) -> float:
            return float(((f.p_x >= 0.2 * (f.p_o + f.p_x)) & (f.p_o + f.p_x > 0)).sum())

        s0, s1, n0, n1 = is_split(a), is_split(b), len(a), len(b)
        checks.append(Check(f"weak: change of the split share {t0:g} -> {t1:g} s", "< 0",
                            lambda level, s0=s0, s1=s1, n0=n0, n1=n1:
                            stats.share_difference(s1, n1, s0, n0, level), below(0.0)))
        checks.append(Check(f"weak: change of mean P_O {t0:g} -> {t1:g} s", "> 0",
                            lambda level, both=both: stats.mean(both.p_o_1 - both.p_o_0, level),
                            above(0.0), "value"))
    return checks


def c4(d: ClaimData) -> list[Check]:
    """naming games, strong: for each game and P_s <= 0.001 the share of runs split at
    convergence (>= 0.2) below 10 % (Clopper-Pearson), and the share at P_s = 0.002 above
    that of the lower P_s pooled (Newcombe interval of the difference above 0)."""
    runs = _need(_cond(d.naming, STRONG), "strong naming-game runs")
    runs = runs[runs.split_at_conv.notna()]
    checks = []
    for game in ("classic", "spatial"):
        g = runs[runs.game == game]
        if g.empty:
            checks.append(_missing(f"{game}, strong", "no converged runs"))
            continue
        low = g[g.p_s <= 0.001 + 1e-12]
        high = g[np.isclose(g.p_s, 0.002)]
        for p_s, sel in low.groupby("p_s"):
            checks.append(_share_check(f"{game}, strong, P_s = {p_s:g}: split at convergence",
                                       float((sel.split_at_conv >= 0.2).sum()), len(sel),
                                       below(0.10), "< 10 %"))
        if len(high) and len(low):
            x1, x0 = float((high.split_at_conv >= 0.2).sum()), float((low.split_at_conv >= 0.2
                                                                      ).sum())
            n1, n0 = len(high), len(low)
            checks.append(Check(f"{game}, strong: split share at P_s = 0.002 minus at lower P_s",
                                "> 0", lambda level, x1=x1, n1=n1, x0=x0, n0=n0:
                                stats.share_difference(x1, n1, x0, n0, level), above(0.0)))
        else:
            checks.append(_missing(f"{game}, strong, P_s = 0.002 against lower P_s",
                                   "needs runs at P_s = 0.002 and below"))
    return checks


# ---------------------------------------------------------------------------------------
# §13.2 naming games
# ---------------------------------------------------------------------------------------
CLASSES = ("OO", "OX", "XO", "XX")


def _uniform_checks(label: str, frame: pd.DataFrame) -> list[Check]:
    w, n = _classes(frame)
    checks = [Check(f"{label}: chi-square against uniform", f"p >= {CHI2_GATE:g}",
                    lambda level, w=w: Interval(stats.chi2_uniform(list(w.values())), math.nan,
                                                math.nan, n), gate(CHI2_GATE), "p")]
    for k in CLASSES:
        checks.append(_share_check(f"{label}: {k}", w[k], n, within(0.18, 0.32),
                                   "within 25 +- 7 points"))
    return checks


def c5(d: ClaimData) -> list[Check]:
    """classic, pooled, each condition: chi-square does not reject uniformity at 1 % and every
    class share's interval lies within 25 +- 7 points (does not hold: one lies outside)."""
    g = _game(d, "classic")
    return [c for p in _conditions(g) for c in _uniform_checks(
        f"classic, {condition_name(p)}", _cond(g, p))]


def c6(d: ClaimData) -> list[Check]:
    """spatial, each condition: the first-letter-O share (OO + OX) and the second-letter-O
    share (OO + XO) above 50 % (Clopper-Pearson) and above the classic game's (Newcombe
    interval of the difference above 0)."""
    sp, cl = _game(d, "spatial"), _game(d, "classic")
    checks = []
    for p in _conditions(sp):
        w, n = _classes(_cond(sp, p))
        wc, nc = _classes(_cond(cl, p))
        for name, keys in (("first letter O", ("OO", "OX")), ("second letter O", ("OO", "XO"))):
            x, xc = sum(w[k] for k in keys), sum(wc[k] for k in keys)
            label = f"spatial, {condition_name(p)}: {name}"
            checks.append(_share_check(label, x, n, above(0.5), "> 50 %"))
            checks.append(Check(f"{label} minus classic", "> 0",
                                lambda level, x=x, n=n, xc=xc, nc=nc:
                                stats.share_difference(x, n, xc, nc, level), above(0.0)))
    return checks


def _oo_checks(label: str, frame: pd.DataFrame) -> list[Check]:
    w, n = _classes(frame)
    checks = [_share_check(f"{label}: OO", w["OO"], n, above(0.30), "> 30 %")]
    for k in ("OX", "XO", "XX"):
        checks.append(Check(f"{label}: OO minus {k}", "> 0",
                            lambda level, k=k: stats.share_comparison(w["OO"], w[k], n, level),
                            above(0.0)))
    return checks


def _xx_checks(label: str, frame: pd.DataFrame) -> list[Check]:
    w, n = _classes(frame)
    checks = [_share_check(f"{label}: XX", w["XX"], n, below(0.20), "< 20 %")]
    for k in ("OO", "OX", "XO"):
        checks.append(Check(f"{label}: XX minus {k}", "< 0",
                            lambda level, k=k: stats.share_comparison(w["XX"], w[k], n, level),
                            below(0.0)))
    return checks


def _complete_checks(label: str, frame: pd.DataFrame) -> list[Check]:
    w, n = _classes(frame)
    return [_share_check(f"{label}: OX + XO", w["OX"] + w["XO"], n, within(0.33, 0.47),
                         "within 33 to 47 %")]


def c7(d: ClaimData) -> list[Check]:
    """spatial, pooled, each condition: the OO share above 30 % (Clopper-Pearson) and above each
    other class (exact conditional comparison: OO's share of the runs in OO or the other
    class above 1/2)."""
    sp = _game(d, "spatial")
    return [c for p in _conditions(sp) for c in _oo_checks(f"spatial, {condition_name(p)}",
                                                           _cond(sp, p))]


def c8(d: ClaimData) -> list[Check]:
    """spatial, pooled, each condition: the XX share below 20 % and below each other class
    (exact conditional comparisons)."""
    sp = _game(d, "spatial")
    return [c for p in _conditions(sp) for c in _xx_checks(f"spatial, {condition_name(p)}",
                                                           _cond(sp, p))]


def c9(d: ClaimData) -> list[Check]:
    """spatial, pooled: the XX share under weak minus under strong below 0 (Newcombe)."""
    sp = _game(d, "spatial")
    (ww, nw), (ws, ns) = _classes(_cond(sp, WEAK)), _classes(_cond(sp, STRONG))
    if not nw or not ns:
        raise NotMeasuredError("needs classified spatial runs under both conditions")
    return [Check("spatial: XX weak minus XX strong", "< 0",
                  lambda level: stats.share_difference(ww["XX"], nw, ws["XX"], ns, level),
                  below(0.0))]


def c10(d: ClaimData) -> list[Check]:
    """spatial, pooled, each condition: the OX + XO share's interval within 33 to 47 % (does not
    hold: wholly outside)."""
    sp = _game(d, "spatial")
    return [c for p in _conditions(sp) for c in _complete_checks(
        f"spatial, {condition_name(p)}", _cond(sp, p))]


def c11(d: ClaimData) -> list[Check]:
    """the parts of C7, C8 and C10 at each P_s and condition separately (simultaneous
    intervals over all of them)."""
    sp = _game(d, "spatial")
    checks = []
    for p in _conditions(sp):
        for p_s in _p_s_values(sp):
            sel = _cond(sp, p)
            sel = sel[np.isclose(sel.p_s, p_s)]
            label = f"spatial, {condition_name(p)}, P_s = {p_s:g}"
            checks += _oo_checks(label, sel) + _xx_checks(label, sel) + _complete_checks(label,
                                                                                         sel)
    return checks


def c12(d: ClaimData) -> list[Check]:
    """classic, each condition: decided (split < 0.2) and split (>= 0.3) runs share one class
    distribution: chi-square homogeneity not rejected at 1 % and each class's share
    difference within +-10 points (Newcombe; does not hold: one wholly outside)."""
    cl = _game(d, "classic")
    checks = []
    for p in _conditions(cl):
        dec, spl = _split_runs(_cond(cl, p))
        label = f"classic, {condition_name(p)}"
        if dec.empty or spl.empty:
            checks.append(_missing(label, "needs both decided and split runs"))
            continue
        (wd, nd), (ws, ns) = _classes(dec), _classes(spl)
        table = [[wd[k] for k in CLASSES], [ws[k] for k in CLASSES]]
        checks.append(Check(f"{label}: chi-square decided against split", f"p >= {CHI2_GATE:g}",
                            lambda level, table=table, m=nd + ns: Interval(
                                stats.chi2_homogeneity(table), math.nan, math.nan, m),
                            gate(CHI2_GATE), "p"))
        for k in CLASSES:
            checks.append(Check(f"{label}: {k} decided minus split", "within +-10 points",
                                lambda level, k=k, wd=wd, nd=nd, ws=ws, ns=ns:
                                stats.share_difference(wd[k], nd, ws[k], ns, level),
                                within(-0.10, 0.10)))
    return checks


def c13(d: ClaimData) -> list[Check]:
    """spatial, each condition (pooled over P_s) with both kinds of runs: OO share decided
    minus split above 0, and OX + XO share split minus decided above 0 (Newcombe)."""
    sp = _game(d, "spatial")
    checks = []
    for p in _conditions(sp):
        dec, spl = _split_runs(_cond(sp, p))
        label = f"spatial, {condition_name(p)}"
        if dec.empty or spl.empty:
            checks.append(_missing(label, "needs both decided and split runs"))
            continue
        (wd, nd), (ws, ns) = _classes(dec), _classes(spl)
        checks.append(Check(f"{label}: OO decided minus split", "> 0",
                            lambda level, wd=wd, nd=nd, ws=ws, ns=ns:
                            stats.share_difference(wd["OO"], nd, ws["OO"], ns, level), above(0)))
        checks.append(Check(f"{label}: OX + XO split minus decided", "> 0",
                            lambda level, wd=wd, nd=nd, ws=ws, ns=ns: stats.share_difference(
                                ws["OX"] + ws["XO"], ns, wd["OX"] + wd["XO"], nd, level),
                            above(0)))
    return checks


def c14(d: ClaimData) -> list[Check]:
    """spatial, both conditions pooled: the OO share among decided runs and the OX + XO share
    among split runs, at P_s = 0.002 minus at 0.0003, both below 0 (Newcombe)."""
    sp = _game(d, "spatial")
    hi, lo = sp[np.isclose(sp.p_s, 0.002)], sp[np.isclose(sp.p_s, 0.0003)]
    if hi.empty or lo.empty:
        raise NotMeasuredError("needs spatial runs at P_s = 0.002 and 0.0003")
    (dh, sh), (dl, sl) = _split_runs(hi), _split_runs(lo)
    (wdh, ndh), (wsh, nsh), (wdl, ndl), (wsl, nsl) = (_classes(f) for f in (dh, sh, dl, sl))
    return [
        Check("spatial: OO among decided, P_s 0.002 minus 0.0003", "< 0",
              lambda level: stats.share_difference(wdh["OO"], ndh, wdl["OO"], ndl, level),
              below(0.0)),
        Check("spatial: OX + XO among split, P_s 0.002 minus 0.0003", "< 0",
              lambda level: stats.share_difference(wsh["OX"] + wsh["XO"], nsh,
                                                    wsl["OX"] + wsl["XO"], nsl, level),
              below(0.0)),
    ]


def c15(d: ClaimData) -> list[Check]:
    """naming games, runs lasting to 12000 s: the share converged by 12000 s above 95 %
    ("every run", Clopper-Pearson; does not hold: below 95 %)."""
    runs = d.naming
    runs = _need(runs[runs.t_max >= 12000.0], "naming-game runs with t_max >= 12000 s")
    done = float((runs.converged.fillna(False).astype(bool) & (runs.t_conv <= 12000.0)).sum())
    return [_share_check(f"converged by 12000 s ({len(runs) - int(done)} censored)", done,
                         len(runs), above(0.95), "> 95 %")]


ORIGINS = ("Cr-Un", "Cr-Co", "Re-Un", "Re-Co")


def c16(d: ClaimData) -> list[Check]:
    """classic, every condition and P_s: the mean per-run share of robots whose first word was
    created while uncommitted (Cr-Un) above 50 % (t interval over runs)."""
    f = d.origin_fractions()
    f = _need(f[f.game == "classic"], "classic-game runs")
    return [Check(f"classic, {condition_name(p)}, P_s = {p_s:g}: Cr-Un", "> 50 %",
                  lambda level, g=g: stats.mean(g["Cr-Un"], level), above(0.5))
            for (p, p_s), g in f.groupby(["p_sigma", "p_s"])]


def c17(d: ClaimData) -> list[Check]:
    """spatial, each condition: for every pair of P_s values the ratio of mean final Cr-Un
    shares within 1/1.5 to 1.5 (log-scale delta-method intervals; does not hold: one pair
    wholly outside)."""
    f = d.origin_fractions()
    f = _need(f[f.game == "spatial"], "spatial-game runs")
    checks = []
    for p, g in f.groupby("p_sigma"):
        groups = {p_s: x["Cr-Un"] for p_s, x in g.groupby("p_s")}
        if len(groups) < 2:
            checks.append(_missing(f"spatial, {condition_name(p)}", "needs two values of P_s"))
        for a, b in itertools.combinations(sorted(groups), 2):
            checks.append(Check(f"spatial, {condition_name(p)}: Cr-Un at P_s {b:g} / {a:g}",
                                "within 1/1.5 to 1.5",
                                lambda level, a=a, b=b, groups=groups: stats.ratio_of_means(
                                    groups[b], groups[a], level), within(1 / 1.5, 1.5), "ratio"))
    return checks


def c18(d: ClaimData) -> list[Check]:
    """spatial, each condition: mean final Cr-Co share at P_s 0.002 minus 0.0003 below 0, and
    Re-Un's above 0 (Welch)."""
    f = d.origin_fractions()
    f = _need(f[f.game == "spatial"], "spatial-game runs")
    checks = []
    for p, g in f.groupby("p_sigma"):
        hi, lo = g[np.isclose(g.p_s, 0.002)], g[np.isclose(g.p_s, 0.0003)]
        label = f"spatial, {condition_name(p)}"
        if hi.empty or lo.empty:
            checks.append(_missing(label, "needs runs at P_s = 0.002 and 0.0003"))
            continue
        checks.append(Check(f"{label}: Cr-Co at P_s 0.002 minus 0.0003", "< 0",
                            lambda level, hi=hi, lo=lo: stats.mean_difference(
                                hi["Cr-Co"], lo["Cr-Co"], level), below(0.0)))
        checks.append(Check(f"{label}: Re-Un at P_s 0.002 minus 0.0003", "> 0",
                            lambda level, hi=hi, lo=lo: stats.mean_difference(
                                hi["Re-Un"], lo["Re-Un"], level), above(0.0)))
    return checks


def c19(d: ClaimData) -> list[Check]:
    """each game and P_s, at 1000, 2000 and 4000 s: each origin's mean share of robots, strong
    minus weak, within +-10 points (Welch; does not hold: one wholly outside)."""
    checks = []
    for t in ORIGIN_TIMES:
        f = d.origin_fractions(t)
        if f.empty:
            break
        for (game, p_s), g in f.groupby(["game", "p_s"]):
            s, w = _cond(g, STRONG), _cond(g, WEAK)
            if s.empty or w.empty:
                continue
            for o in ORIGINS:
                checks.append(Check(f"{game}, P_s = {p_s:g}, {t:g} s: {o} strong minus weak",
                                    "within +-10 points",
                                    lambda level, s=s, w=w, o=o: stats.mean_difference(
                                        s[o], w[o], level), within(-0.10, 0.10)))
    if not checks:
        raise NotMeasuredError("needs naming-game runs under both conditions")
    return checks


# ---------------------------------------------------------------------------------------
# §13.3 topology
# ---------------------------------------------------------------------------------------
def _blocks(d: ClaimData, p: int | None) -> pd.DataFrame:
    b = d.neighbourhood_blocks
    if b.empty:
        return b
    if p is None:
        return b[b.locked == "exploring"]
    return b[(b.locked == "committed") & (b.locked_p == p)]


def c20(d: ClaimData) -> list[Check]:
    """locked, p = 3: P(all neighbours >= 5) minus that of the all-exploring swarm above 0
    (Welch over time blocks)."""
    p3 = _need(_blocks(d, 3), "locked runs with |P_A| = 3 and contacts")
    ex = _need(_blocks(d, None), "all-exploring runs with contacts")
    return [Check("p = 3 minus exploring: P(>= 5 neighbours)", "> 0",
                  lambda level: stats.mean_difference(p3.p_5_or_more, ex.p_5_or_more, level),
                  above(0.0))]


def c21(d: ClaimData) -> list[Check]:
    """locked, p = 3: mean P(no other-population neighbour) above 0.9 (t interval over time
    blocks)."""
    p3 = _need(_blocks(d, 3), "locked runs with |P_A| = 3 and contacts")
    return [Check("p = 3: P(other = 0)", "> 0.9",
                  lambda level: stats.mean(p3.p_no_other, level), above(0.9), "value")]


def c22(d: ClaimData) -> list[Check]:
    """locked: P(other = 0) at p = 22 minus at p = 3 below 0 (Welch), at p = 22 above 0.5, and
    at p = 22 the mean own-population count minus the other-population count above 0
    (paired t over blocks)."""
    p3 = _need(_blocks(d, 3), "locked runs with |P_A| = 3 and contacts")
    p22 = _need(_blocks(d, 22), "locked runs with |P_A| = 22 and contacts")
    return [
        Check("P(other = 0), p = 22 minus p = 3", "< 0",
              lambda level: stats.mean_difference(p22.p_no_other, p3.p_no_other, level),
              below(0.0), "value"),
        Check("p = 22: P(other = 0)", "> 0.5", lambda level: stats.mean(p22.p_no_other, level),
              above(0.5), "value"),
        Check("p = 22: mean own minus other neighbours", "> 0",
              lambda level: stats.mean(p22.mean_same - p22.mean_other, level), above(0.0),
              "value"),
    ]


def c23(d: ClaimData) -> list[Check]:
    """runs with contacts: the share of contact time between robots committed to different
    sources that lies in the nest area (a robot of the pair inside the nest when the
    contact began; the table has no later positions; contacts from 1000 s on, as for the
    neighbourhoods) above 90 % (ratio estimator over runs)."""
    c = _need(d.between_contacts, "runs with contacts between the two populations")
    return [Check("between-population contact time in the nest area", "> 90 %",
                  lambda level: stats.ratio(c.nest_seconds, c.seconds, level), above(0.9))]


def _spatial_rates(d: ClaimData, game: str = "spatial") -> pd.DataFrame:
    r = d.rates
    r = r[(r.game == game) & (r.seconds > 0)]
    return _need(r, f"{game}-game runs lasting past {RATE_WINDOW[0]:g} s")


def c24(d: ClaimData) -> list[Check]:
    """spatial, §8.3 window: games within over games between above 1 in every condition and
    P_s (ratio estimator over runs), and each rate grows from each P_s to the next (ratio
    of pooled rates above 1)."""
    r = _spatial_rates(d)
    checks = []
    for (p, p_s), g in r.groupby(["p_sigma", "p_s"]):
        checks.append(Check(f"{condition_name(p)}, P_s = {p_s:g}: within / between", "> 1",
                            lambda level, g=g: stats.ratio(g.within, g.between, level),
                            above(1.0), "ratio"))
    for p, g in r.groupby("p_sigma"):
        values = _p_s_values(g)
        for a, b in itertools.pairwise(values):
            ga, gb = g[np.isclose(g.p_s, a)], g[np.isclose(g.p_s, b)]
            for kind in ("within", "between"):
                checks.append(Check(f"{condition_name(p)}: {kind} rate at P_s {b:g} / {a:g}",
                                    "> 1", lambda level, ga=ga, gb=gb, kind=kind:
                                    stats.ratio_of_ratios(gb[kind], gb.seconds, ga[kind],
                                                          ga.seconds, level),
                                    above(1.0), "ratio"))
    return checks


def c25(d: ClaimData) -> list[Check]:
    """spatial: the move rate at every pair of P_s values within a factor 1.5 (ratio of pooled
    rates within 1/1.5 to 1.5), each condition; and strong over weak, pooled over P_s,
    above 1."""
    r = _spatial_rates(d)
    checks = []
    for p, g in r.groupby("p_sigma"):
        for a, b in itertools.combinations(_p_s_values(g), 2):
            ga, gb = g[np.isclose(g.p_s, a)], g[np.isclose(g.p_s, b)]
            checks.append(Check(f"{condition_name(p)}: move rate at P_s {b:g} / {a:g}",
                                "within 1/1.5 to 1.5", lambda level, ga=ga, gb=gb:
                                stats.ratio_of_ratios(gb.moves, gb.seconds, ga.moves,
                                                      ga.seconds, level),
                                within(1 / 1.5, 1.5), "ratio"))
    s, w = _cond(r, STRONG), _cond(r, WEAK)
    if len(s) and len(w):
        checks.append(Check("move rate strong / weak", "> 1", lambda level: stats.ratio_of_ratios(
            s.moves, s.seconds, w.moves, w.seconds, level), above(1.0), "ratio"))
    else:
        checks.append(_missing("move rate strong / weak", "needs both conditions"))
    return checks


def c26(d: ClaimData) -> list[Check]:
    """spatial, every condition and P_s: moves over games within and between below 1, and at
    P_s = 0.002 moves over games between below 1 (ratio estimators over runs)."""
    r = _spatial_rates(d)
    checks = []
    for (p, p_s), g in r.groupby(["p_sigma", "p_s"]):
        checks.append(Check(f"{condition_name(p)}, P_s = {p_s:g}: moves / games", "< 1",
                            lambda level, g=g: stats.ratio(g.moves, g.within + g.between, level),
                            below(1.0), "ratio"))
        if np.isclose(p_s, 0.002):
            checks.append(Check(f"{condition_name(p)}, P_s = {p_s:g}: moves / games between",
                                "< 1", lambda level, g=g: stats.ratio(g.moves, g.between, level),
                                below(1.0), "ratio"))
    return checks


def c27(d: ClaimData) -> list[Check]:
    """spatial, every condition and P_s: moves over games between below 1 (ratio estimator)."""
    r = _spatial_rates(d)
    return [Check(f"{condition_name(p)}, P_s = {p_s:g}: moves / games between", "< 1",
                  lambda level, g=g: stats.ratio(g.moves, g.between, level), below(1.0), "ratio")
            for (p, p_s), g in r.groupby(["p_sigma", "p_s"])]


def c28(d: ClaimData) -> list[Check]:
    """every condition, P_s and rate (within, between, moves): classic over spatial within
    1/1.5 to 1.5 (ratio of pooled rates; does not hold: one wholly outside)."""
    sp, cl = _spatial_rates(d), _spatial_rates(d, "classic")
    checks = []
    for (p, p_s), g in sp.groupby(["p_sigma", "p_s"]):
        c = cl[np.isclose(cl.p_sigma, p) & np.isclose(cl.p_s, p_s)]
        if c.empty:
            continue
        for kind in ("within", "between", "moves"):
            checks.append(Check(f"{condition_name(p)}, P_s = {p_s:g}: {kind} classic / spatial",
                                "within 1/1.5 to 1.5", lambda level, c=c, g=g, kind=kind:
                                stats.ratio_of_ratios(c[kind], c.seconds, g[kind], g.seconds,
                                                      level), within(1 / 1.5, 1.5), "ratio"))
    if not checks:
        raise NotMeasuredError("needs classic and spatial runs of the same conditions")
    return checks


# ---------------------------------------------------------------------------------------
# §13.4 category game
# ---------------------------------------------------------------------------------------
def _category(d: ClaimData) -> pd.DataFrame:
    return _need(d.category, "category-game runs")


def c29(d: ClaimData) -> list[Check]:
    """each r0 and P_s, words and categories per robot: holds when the per-run value at the
    mean curve's peak minus at the end is above 0 (paired t); does not hold when the value
    at the end minus at half-time is above 0 (still rising at the end)."""
    curves = _need(d.category_curves, "category-game runs")
    checks = []
    for (r0, p_s), g in curves.groupby(["r0", "p_s"]):
        for column, name in (("words", "distinct words"), ("categories", "categories per robot")):
            wide = g.pivot_table(index="run_id", columns="t", values=column)
            curve = wide.mean()
            t_peak, t_end = float(curve.idxmax()), float(curve.index.max())
            t_mid = float(curve.index[min(np.searchsorted(curve.index, t_end / 2),
                                          len(curve) - 1)])
            fall = (wide[t_peak] - wide[t_end]).to_numpy()
            rise = (wide[t_end] - wide[t_mid]).to_numpy()

            def compute(level: float, fall=fall, rise=rise) -> tuple[Interval, str]:
                iv, still_rising = stats.mean(fall, level), stats.mean(rise, level)
                if still_rising.defined and still_rising.lo > 0:
                    return iv, FAILS
                return iv, HOLDS if iv.defined and iv.lo > 0 else INCONCLUSIVE

            checks.append(Check(f"r0 = {r0:g}, P_s = {p_s:g}: {name} at the peak "
                                f"({t_peak:g} s) minus at the end",
                                "> 0; does not hold if rising after half-time", compute,
                                kind="value"))
    return checks


def c30(d: ClaimData) -> list[Check]:
    """each r0, runs lasting to 40000 s pooled over P_s: the share reaching word convergence by
    40000 s above 50 % (Clopper-Pearson)."""
    c = _category(d)
    c = _need(c[c.t_max >= 40000.0], "category-game runs with t_max >= 40000 s")
    return [_share_check(f"r0 = {r0:g}: word convergence by 40000 s",
                         float((g.t_word_conv <= 40000.0).sum()), len(g), above(0.5), "> 50 %")
            for r0, g in c.groupby("r0")]


def _steps(c: pd.DataFrame, by: str | None, x: str, value: Callable[[pd.DataFrame], pd.Series],
           name: str, direction: str, log: bool = False) -> list[Check]:
    """For each group of ``by`` (or all runs), each step between consecutive values of
    ``x``: the mean of ``value`` at the larger minus at the smaller, above 0 (``up``) or
    below 0 (``down``), Welch."""
    groups = [(None, c)] if by is None else list(c.groupby(by))
    checks = []
    for key, g in groups:
        values = sorted(g[x].unique())
        if len(values) < 2:
            raise NotMeasuredError(f"needs category-game runs at two values of {x} or more")
        for a, b in itertools.pairwise(values):
            lo, hi = value(g[g[x] == a]), value(g[g[x] == b])
            where = "" if key is None else f"{by} = {key:g}: "
            checks.append(Check(f"{where}{name}, {x} {b:g} minus {a:g}",
                                "> 0" if direction == "up" else "< 0",
                                lambda level, lo=lo, hi=hi: stats.mean_difference(hi, lo, level),
                                above(0.0) if direction == "up" else below(0.0), "value"))
    return checks


def c31(d: ClaimData) -> list[Check]:
    """each P_s, each step between consecutive r0: the mean numbers of categories and of words
    created per run fall (Welch interval of the difference below 0)."""
    c = _category(d)
    return (_steps(c, "p_s", "r0", lambda g: g.categories_created, "categories created",
                   "down")
            + _steps(c, "p_s", "r0", lambda g: g.n_words_created, "words created", "down"))
def category_convergence_losses(events: pd.DataFrame, runs: pd.DataFrame) -> pd.DataFrame:
    """Replays the categories of every run that reached category convergence (docs/model.md
    §9.6: every robot holds exactly one category of A and one of B, checked after the
    events of each instant): the replayed first instant, whether the convergence was lost
    after it before word convergence (or the end), and the first loss's duration (censored
    at that end when not regained)."""
    rows = []
    by_run = runs.set_index("run_id")
    for run_id, ev in events.groupby("run_id", sort=False):
        r = by_run.loc[run_id]
        n = int(r.n_robots)
        stop = float(r.t_word_conv) if pd.notna(r.t_word_conv) else float(r.t_end)
        ev = ev.sort_values("t", kind="stable")
        ts = ev.t.to_numpy(dtype=float)
        robots = ev.robot.to_numpy(dtype=np.int64)
        cats = ev.category.to_numpy(dtype=np.int64)
        absorbed = (ev.event == "absorbed").to_numpy()
        srcs = (ev.source != "A").to_numpy().astype(np.int64)
        counts = np.zeros((n, 2), dtype=np.int64)
        good = 0  # robots holding exactly one category of each source
        source: dict[tuple[int, int], int] = {}
        first = lost_at = regained_at = None
        for i in range(len(ts)):
            robot = int(robots[i])
            key = (robot, int(cats[i]))
            before = counts[robot, 0] == 1 and counts[robot, 1] == 1
            old = source.pop(key, None)
            if old is not None:
                counts[robot, old] -= 1
            if not absorbed[i]:
                source[key] = int(srcs[i])
                counts[robot, srcs[i]] += 1
            good += int(counts[robot, 0] == 1 and counts[robot, 1] == 1) - int(before)
            if i + 1 < len(ts) and ts[i + 1] == ts[i]:
                continue  # the condition is read after every event of an instant
            ok, t = good == n, float(ts[i])
            if first is None:
                if ok:
                    first = t
            elif lost_at is None:
                if not ok and t < stop:
                    lost_at = t
            elif ok:
                regained_at = t
                break
        if first is None:
            continue
        end = regained_at if regained_at is not None else float(r.t_end)
        rows.append({"run_id": run_id, "t_cat_conv": first, "lost": lost_at is not None,
                     "t_lost": lost_at, "regained": regained_at is not None,
                     "duration": (end - lost_at) if lost_at is not None else math.nan})
    return pd.DataFrame(rows, columns=["run_id", "t_cat_conv", "lost", "t_lost", "regained",
                                       "duration"])


QUICK_REGAIN_S = 1000.0


def c32(d: ClaimData) -> list[Check]:
    """runs with category convergence: the share that lose it before word convergence below
    20 % ("few", Clopper-Pearson), and the Kaplan-Meier median time to regain it below
    1000 s ("quickly"; not regained by the end: censored)."""
    c = _category(d)
    conv = c[c.t_cat_conv.notna()]
    if conv.empty:
        raise NotMeasuredError("needs category-game runs that reach category convergence")
    losses = category_convergence_losses(d.category_events, conv)
    lost = losses[losses.lost]
    checks = [_share_check("runs losing category convergence", float(len(lost)), len(losses),
                           below(0.20), "< 20 %")]
    if len(lost):
        checks.append(Check("median time to regain it", f"< {QUICK_REGAIN_S:g} s",
                            lambda level: stats.km_median(lost.duration, lost.regained,
                                                          level).median,
                            below(QUICK_REGAIN_S), "time"))
    return checks


def _times(g: pd.DataFrame, column: str) -> tuple[np.ndarray, np.ndarray]:
    done = g[column].notna().to_numpy()
    return np.where(done, g[column], g.t_end), done


def _aft(g: pd.DataFrame, column: str, level: float) -> Interval:
    t, done = _times(g, column)
    return stats.aft_slope(t, done, np.log10(g.p_s.to_numpy(dtype=float)), level)


def _slope_difference(a: Interval, b: Interval, level: float) -> Interval:
    if not (a.defined and b.defined):
        return Interval(math.nan, math.nan, math.nan, a.n + b.n)
    z = stats._z(level)
    se = math.hypot((a.hi - a.lo) / (2 * z), (b.hi - b.lo) / (2 * z))
    diff = a.estimate - b.estimate
    return Interval(diff, diff - z * se, diff + z * se, a.n + b.n)


def c33(d: ClaimData) -> list[Check]:
    """each r0: the slope of log10 word-convergence time on log10 P_s below 0 (Weibull AFT,
    unconverged runs censored at their end; fewer than 5 converged runs: inconclusive),
    and for each pair of consecutive r0 the larger r0's slope minus the smaller's below 0
    (a larger relative fall)."""
    c = _category(d)
    values = sorted(c.r0.unique())
    checks = [Check(f"r0 = {r0:g}: slope of log t_word on log P_s", "< 0",
                    lambda level, r0=r0: _aft(c[c.r0 == r0], "t_word_conv", level), below(0.0),
                    "value") for r0 in values]
    for a, b in itertools.pairwise(values):
        checks.append(Check(f"slope at r0 = {b:g} minus at r0 = {a:g}", "< 0",
                            lambda level, a=a, b=b: _slope_difference(
                                _aft(c[c.r0 == b], "t_word_conv", level),
                                _aft(c[c.r0 == a], "t_word_conv", level), level),
                            below(0.0), "value"))
    return checks


NO_ADVANTAGE_SLOPE = -0.25


def c34(d: ClaimData) -> list[Check]:
    """category-convergence times: the log-rank test across r0 (pooled P_s) rejects equality at
    1 %; at r0 = 0.4 the AFT slope on log10 P_s below 0; at r0 = 0.2 above -0.25 (no real
    advantage: less than a factor 1.6 over the paper's range of P_s)."""
    c = _category(d)
    t, done = _times(c, "t_cat_conv")
    checks = [Check("log-rank test of t_cat across r0", "p < 0.01",
                    lambda level: Interval(stats.logrank(t, done, c.r0.to_numpy()), math.nan,
                                           math.nan, len(c)),
                    lambda iv: HOLDS if iv.estimate < 0.01 else INCONCLUSIVE, "p")]
    for r0, test, rule in ((0.4, below(0.0), "< 0"), (0.2, above(NO_ADVANTAGE_SLOPE),
                                                      f"> {NO_ADVANTAGE_SLOPE:g}")):
        g = c[np.isclose(c.r0, r0)]
        label = f"r0 = {r0:g}: slope of log t_cat on log P_s"
        if g.empty:
            checks.append(_missing(label, f"needs runs at r0 = {r0:g}"))
            continue
        checks.append(Check(label, rule, lambda level, g=g: _aft(g, "t_cat_conv", level), test,
                            "value"))
    return checks


def c35(d: ClaimData) -> list[Check]:
    """each P_s, each step between consecutive r0: the mean final position error grows
    (Welch interval of the difference above 0)."""
    return _steps(_category(d), "p_s", "r0", lambda g: g.final_position_error,
                  "position error", "up")


def c36(d: ClaimData) -> list[Check]:
    """each r0, each step between consecutive P_s: the mean final position error grows
    (Welch)."""
    return _steps(_category(d), "r0", "p_s", lambda g: g.final_position_error,
                  "position error", "up")


def c37(d: ClaimData) -> list[Check]:
    """all category runs (P_s pooled), each step between consecutive r0: the mean final radius
    grows (Welch)."""
    return _steps(_category(d), None, "r0", lambda g: g.final_radius, "final radius", "up")


def c38(d: ClaimData) -> list[Check]:
    """all category runs (P_s pooled), each step between consecutive r0: the mean of final
    radius / r0 falls (Welch)."""
    return _steps(_category(d), None, "r0", lambda g: g.final_radius / g.r0,
                  "final radius / r0", "down")


# ---------------------------------------------------------------------------------------
# the registry
# ---------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Claim:
    id: str
    group: str
    text: str
    evaluate: Callable[[ClaimData], list[Check]] = field(repr=False)

    @property
    def rule(self) -> str:
        return " ".join((self.evaluate.__doc__ or "").split())


FORAGING, NAMING, TOPOLOGY, CATEGORY = "foraging", "naming games", "topology", "category game"
CLAIMS: list[Claim] = [
    Claim("C1", FORAGING, "strong cross-inhibition: rapid consensus on one source", c1),
    Claim("C2", FORAGING, "weak cross-inhibition: the swarm stays split, few uncommitted", c2),
    Claim("C3", FORAGING, "weak: given time, the swarm moves towards consensus", c3),
    Claim("C4", FORAGING, "strong: runs split at convergence are very rare, except at high P_s",
          c4),
    Claim("C5", NAMING, "classic: the classes are close to uniform", c5),
    Claim("C6", NAMING, "spatial: words matching the selected source are favoured", c6),
    Claim("C7", NAMING, "spatial: OO is strongly favoured", c7),
    Claim("C8", NAMING, "spatial: XX is disfavoured", c8),
    Claim("C9", NAMING, "spatial: XX especially disfavoured under weak cross-inhibition", c9),
    Claim("C10", NAMING, "spatial: complete naming (OX + XO) in about 40 % of the runs", c10),
    Claim("C11", NAMING, "spatial: C7, C8 and C10 hold at every P_s", c11),
    Claim("C12", NAMING, "classic: the split at convergence does not change the classes", c12),
    Claim("C13", NAMING, "spatial: matching when decided, completeness when split", c13),
    Claim("C14", NAMING, "spatial: matching and completeness slightly worse at high P_s", c14),
    Claim("C15", NAMING, "every naming-game run converges by 12000 s", c15),
    Claim("C16", NAMING, "classic: most first words are created by uncommitted robots", c16),
    Claim("C17", NAMING, "spatial: Cr-Un does not depend on P_s", c17),
    Claim("C18", NAMING, "spatial: Cr-Co falls and Re-Un grows with P_s", c18),
    Claim("C19", NAMING, "first-word origins: strong is like weak", c19),
    Claim("C20", TOPOLOGY, "small sub-population: large neighbourhoods, above an exploring "
          "swarm's", c20),
    Claim("C21", TOPOLOGY, "small sub-population: practically no other-population neighbour",
          c21),
    Claim("C22", TOPOLOGY, "even splits: more interactions between populations, still within "
          "dominate", c22),
    Claim("C23", TOPOLOGY, "interactions between populations are confined to the nest", c23),
    Claim("C24", TOPOLOGY, "games within exceed games between; both grow with P_s", c24),
    Claim("C25", TOPOLOGY, "moves between populations: independent of P_s, more under strong",
          c25),
    Claim("C26", TOPOLOGY, "moves are rarer than games, especially at high P_s", c26),
    Claim("C27", TOPOLOGY, "moves are rarer than games between populations", c27),
    Claim("C28", TOPOLOGY, "the classic game's rates match the spatial game's", c28),
    Claim("C29", CATEGORY, "words and categories proliferate, then fall", c29),
    Claim("C30", CATEGORY, "most runs reach word convergence for every r0", c30),
    Claim("C31", CATEGORY, "fewer categories and words are created for larger r0", c31),
    Claim("C32", CATEGORY, "category convergence is rarely lost, and regained quickly", c32),
    Claim("C33", CATEGORY, "word convergence time falls with P_s, more for larger r0", c33),
    Claim("C34", CATEGORY, "category convergence time depends on r0; P_s helps at large r0 "
          "only", c34),
    Claim("C35", CATEGORY, "the position error grows with r0", c35),
    Claim("C36", CATEGORY, "the position error grows with P_s", c36),
    Claim("C37", CATEGORY, "the final radius grows with r0", c37),
    Claim("C38", CATEGORY, "the relative growth of the radius falls with r0", c38),
]
RULES: dict[str, str] = {c.id: c.rule for c in CLAIMS}


def _deciding(parts: list[Part], verdict: str) -> Part | None:
    chosen = [p for p in parts if p.verdict == verdict] or parts
    defined = [p for p in chosen if p.iv.defined]
    return (defined or chosen)[0] if chosen else None


def _detail(parts: list[Part], limit: int = 8) -> str:
    if len(parts) <= limit:
        return "; ".join(p.text() for p in parts)
    counts = pd.Series([p.verdict for p in parts]).value_counts()
    head = ", ".join(f"{n} {v}" for v, n in counts.items())
    shown = [p for p in parts if p.verdict != HOLDS][:limit] or parts[:limit]
    more = "" if len(shown) == len(parts) else f"; ... ({len(parts) - len(shown)} more)"
    return f"{len(parts)} parts ({head}): " + "; ".join(p.text() for p in shown) + more


def evaluate_claim(claim: Claim, data: ClaimData, alpha: float = ALPHA) -> dict:
    """One claim's row (see ``evaluate_claims``)."""
    row = {"id": claim.id, "group": claim.group, "text": claim.text, "estimate": math.nan,
           "lo": math.nan, "hi": math.nan, "n": 0.0}
    try:
        checks = claim.evaluate(data)
    except NotMeasuredError as exc:
        return {**row, "verdict": NOT_MEASURED, "measured": "", "detail": f"not measured: {exc}"}
    if not checks:
        return {**row, "verdict": NOT_MEASURED, "measured": "", "detail": "no data"}
    level = 1 - alpha / len(checks)
    parts = [c.run(level) for c in checks]
    verdict = combine([p.verdict for p in parts])
    top = _deciding(parts, verdict)
    level_text = f"simultaneous {100 * (1 - alpha):g} % intervals over {len(parts)} parts"
    return {**row, "estimate": top.iv.estimate, "lo": top.iv.lo, "hi": top.iv.hi,
            "n": float(top.iv.n), "verdict": verdict,
            "measured": f"{top.label} {top.measured()} ({top.rule})",
            "detail": f"{_detail(parts)} [{level_text}]"}


def evaluate(data: ClaimData, ids: Sequence[str] | None = None,
             alpha: float = ALPHA) -> pd.DataFrame:
    """The claims (all, or those of ``ids``) on the tables of ``data``."""
    wanted = [c for c in CLAIMS if ids is None or c.id in set(ids)]
    return pd.DataFrame([evaluate_claim(c, data, alpha) for c in wanted], columns=COLUMNS)


def evaluate_claims(store: Store, runs_filter_sql: str | None = None,
                    run_ids: Sequence[str] | None = None,
                    ids: Sequence[str] | None = None, alpha: float = ALPHA) -> pd.DataFrame:
    """Every claim of docs/model.md §13 (or those of ``ids``) on the runs of ``store`` that
    ``runs_filter_sql`` (a SQL condition on the runs table, e.g. ``"seed < 10"``) and
    ``run_ids`` keep. Columns: id, group, text, estimate, lo, hi (the deciding part's
    number and its simultaneous interval), n (its units), verdict (holds, does not hold,
    inconclusive, not measured), measured (that part, formatted) and detail (every part)."""
    with runs_subset(store, runs_filter_sql, run_ids):
        return evaluate(ClaimData(store), ids, alpha)


def summary_counts(claims: pd.DataFrame) -> dict[str, int]:
    """How many claims have each verdict (every verdict, zeros included)."""
    counts = claims.verdict.value_counts()
    return {v: int(counts.get(v, 0)) for v in VERDICTS}
