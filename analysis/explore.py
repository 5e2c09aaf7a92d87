"""``abm explore``: a sensitivity study over configuration keys, in one command.

A **spec** (YAML, ``configs/explore/*.yaml``) names a design over config keys, the base
experiments each point is run on and the seeds; ``run_study`` simulates every point on
every base through the resumable sweep (one database), then ``analyse`` computes per
point the paper's observables with 95 % intervals (a tidy table), the claims of
docs/model.md §13 on that point's runs only, and the sensitivity of each observable to
each key. The spec format::

    study: naming                 # a name; experiments are named STUDY__KEY__BASE
    description: ...
    design: morris                # factorial | morris | sobol
    trajectories: 3               # morris: trajectories r (points: r (k + 1))
    levels: 4                     # morris: grid levels
    samples: 64                   # sobol: base samples N (points: N (k + 2))
    sample_seed: 1                # seed of the sampled designs
    seeds: 20                     # seeds per base (a base may give its own)
    set: {record_contacts: true}  # keys applied to every run of the study
    factors:
      p_read: {range: [0.1, 1.0]}            # a continuous factor (factorial: its ends,
      p_return: {range: [0.0005, 0.02], log: true}   # or `levels: n` evenly spaced)
      visit: [uniform, depth]                # a list: the values (levels)
      second_letter_at: [t2, t_conv]         # analysis-only: evaluated on the same runs
    extra_points:                 # points added to the design (missing factors: default)
      - {}                        # {} is the literal defaults
    bases:                        # each point is run on each base
      - nss_end                   # a packaged experiment (its keys and grid)
      - spatial_strong: {game: spatial, p_sigma: 0.7, p_s: 0.001}
      - category: {game: category, p_sigma: 0.0, t_max: 40000, seeds: 8}

Order of the keys of a run: defaults < profile < ``set`` < the base's keys < the point's
factor values. Keys that do not change a run (``second_letter_at``: every naming run
stores both class weight sets) cost no simulation; keys that a base's game ignores (the
naming-game keys in a foraging-only base, the category keys in a naming game) are held at
their default for that base, so points that differ only there share runs.

Tables written into the study's database: ``explore_points`` (one row per point: its
factor values as JSON and the unit coordinates of the design), ``explore_point_runs``
(point -> the experiments of its runs) and, from ``analyse``, ``explore_observables`` (the
tidy table: study, point, observable, game, condition, r0, estimate, lo, hi, n, method),
``explore_claims`` (one row per point and claim) and ``explore_sensitivity``.
"""

from __future__ import annotations

import contextlib
import hashlib
import itertools
import json
import math
import os
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import pandas as pd

from abm.config import (
    CONFIG_KEYS,
    META_KEYS,
    ConfigError,
    RunSpec,
    _read_yaml,
    build_experiment,
    check_name,
    check_value,
    load_defaults,
    parse_seeds,
    resolve_config,
)

DESIGNS = ("factorial", "morris", "sobol")
ANALYSIS_KEYS = frozenset({"second_letter_at"})  # change the analysis, not the runs
# keys a game kind ignores: held at their default in that base (shared runs)
IGNORED_BY = {
    "none": frozenset({"p_s", "hear_while_speaking", "uncommitted_play", "second_letter_at",
                       "r0", "category_match", "stop_at_convergence"}),
    "naming": frozenset({"r0", "category_match"}),
    "category": frozenset({"second_letter_at"}),
}
SPEC_KEYS = ("study", "description", "design", "trajectories", "levels", "samples",
             "sample_seed", "seeds", "set", "factors", "bases", "extra_points")
BOOT_B = 1000
BOOT_SEED = 20240601
LEVEL = 0.95

if TYPE_CHECKING:
    from abm.store import Store


# ---------------------------------------------------------------------------------------
# the spec
# ---------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Factor:
    """One key of the design: a list of values, or a continuous range."""

    key: str
    values: tuple[Any, ...] = ()          # discrete levels
    low: float | None = None              # continuous range
    high: float | None = None
    log: bool = False
    levels: int = 2                       # factorial levels of a range

    @property
    def discrete(self) -> bool:
        return bool(self.values)

    def from_unit(self, u: float) -> Any:
        """The value at unit coordinate ``u`` in [0, 1] (a level index for lists)."""
        if self.discrete:
            i = min(int(math.floor(u * len(self.values))), len(self.values) - 1)
            return self.values[max(i, 0)]
        lo, hi = float(self.low), float(self.high)
        if self.log:
            x = math.exp(math.log(lo) + u * (math.log(hi) - math.log(lo)))
        else:
            x = lo + u * (hi - lo)
        return check_value(self.key, float(f"{x:.6g}"))

    def to_unit(self, value: Any) -> float:
        if self.discrete:
            i = self.values.index(value)
            return (i + 0.5) / len(self.values)
        lo, hi = float(self.low), float(self.high)
        if self.log:
            return (math.log(value) - math.log(lo)) / (math.log(hi) - math.log(lo))
        return (float(value) - lo) / (hi - lo)

    def factorial_values(self) -> tuple[Any, ...]:
        if self.discrete:
            return self.values
        return tuple(self.from_unit(i / (self.levels - 1)) for i in range(self.levels))


@dataclass(frozen=True)
class Base:
    name: str
    data: Mapping[str, Any]
    seeds: Any = None


@dataclass(frozen=True)
class Study:
    name: str
    design: str
    factors: dict[str, Factor]
    bases: tuple[Base, ...]
    seeds: Any = 10
    set: Mapping[str, Any] = field(default_factory=dict)
    trajectories: int = 4
    levels: int = 4
    samples: int = 16
    sample_seed: int = 1
    extra_points: tuple[Mapping[str, Any], ...] = ()
    description: str = ""


def _factor(key: str, raw: Any) -> Factor:
    if key not in CONFIG_KEYS:
        raise ConfigError(f"factors.{key}: unknown key (allowed: those of configs/defaults.yaml)")
    if isinstance(raw, list):
        if len(raw) < 2:
            raise ConfigError(f"factors.{key}: expected at least two values, got {raw!r}")
        values = tuple(check_value(key, v) for v in raw)
        if len(set(map(repr, values))) < len(values):
            raise ConfigError(f"factors.{key}: a value is listed twice")
        return Factor(key, values=values)
    if isinstance(raw, dict):
        extra = set(raw) - {"range", "log", "levels"}
        if extra:
            raise ConfigError(f"factors.{key}: unknown field {sorted(extra)[0]!r} "
                              "(allowed: range, log, levels)")
        rng = raw.get("range")
        if not isinstance(rng, list) or len(rng) != 2:
            raise ConfigError(f"factors.{key}.range: expected [low, high], got {rng!r}")
        low, high = (float(check_value(key, v)) for v in rng)
        if not low < high:
            raise ConfigError(f"factors.{key}.range: expected low < high, got {rng!r}")
        log = raw.get("log", False)
        if not isinstance(log, bool):
            raise ConfigError(f"factors.{key}.log: expected true or false, got {log!r}")
        if log and low <= 0:
            raise ConfigError(f"factors.{key}.range: a log range needs low > 0, got {rng!r}")
        levels = raw.get("levels", 2)
        if isinstance(levels, bool) or not isinstance(levels, int) or levels < 2:
            raise ConfigError(f"factors.{key}.levels: expected an integer >= 2, got {levels!r}")
        return Factor(key, low=low, high=high, log=log, levels=levels)
    raise ConfigError(f"factors.{key}: expected a list of values or {{range: [low, high]}}, "
                      f"got {raw!r}")


def _base(item: Any, i: int) -> Base:
    if isinstance(item, str):
        source = resolve_config(item)
        data = _read_yaml(source)
        name = check_name(data.get("experiment", Path(str(item)).stem), f"bases[{i}]")
        return Base(name, {k: v for k, v in data.items() if k not in ("experiment",
                                                                       "description", "seeds")})
    if isinstance(item, dict) and len(item) == 1:
        (name, data), = item.items()
        name = check_name(name, f"bases[{i}]")
        if data is None:
            data = {}
        if not isinstance(data, dict):
            raise ConfigError(f"bases[{i}].{name}: expected a mapping of keys, got {data!r}")
        for key in data:
            if key not in CONFIG_KEYS and key not in ("seeds", "grid"):
                raise ConfigError(f"bases[{i}].{name}.{key}: unknown key")
        seeds = data.get("seeds")
        return Base(name, {k: v for k, v in data.items() if k != "seeds"}, seeds)
    raise ConfigError(f"bases[{i}]: expected a packaged experiment name or {{NAME: {{keys}}}}, "
                      f"got {item!r}")


def parse_study(data: Mapping[str, Any], name: str = "study") -> Study:
    """A study from a spec mapping (see the module's docstring); ConfigError on bad input."""
    extra = [k for k in data if k not in SPEC_KEYS]
    if extra:
        raise ConfigError(f"{extra[0]}: unknown spec field (allowed: {', '.join(SPEC_KEYS)})")
    study = check_name(data.get("study", name), "study")
    if "__" in study:
        raise ConfigError(f"study: {study!r} must not contain '__' (it separates the parts of "
                          "the experiment names)")
    design = data.get("design", "factorial")
    if design not in DESIGNS:
        raise ConfigError(f"design: expected one of {', '.join(DESIGNS)}; got {design!r}")
    raw_factors = data.get("factors")
    if not isinstance(raw_factors, dict) or not raw_factors:
        raise ConfigError("factors: expected a mapping of config keys to values or ranges")
    factors = {k: _factor(k, v) for k, v in raw_factors.items()}
    raw_bases = data.get("bases")
    if not isinstance(raw_bases, list) or not raw_bases:
        raise ConfigError("bases: expected a list of packaged experiments or {NAME: {keys}}")
    bases = tuple(_base(b, i) for i, b in enumerate(raw_bases))
    names = [b.name for b in bases]
    if len(set(names)) < len(names) or any("__" in n for n in names):
        raise ConfigError(f"bases: names must differ and hold no '__', got {names}")
    settings = data.get("set") or {}
    if not isinstance(settings, dict):
        raise ConfigError("set: expected a mapping of config keys")
    for k, v in settings.items():
        check_value(k, v)
    extra_points = data.get("extra_points") or []
    if not isinstance(extra_points, list) or not all(isinstance(p, dict) for p in extra_points):
        raise ConfigError("extra_points: expected a list of mappings of factor values")
    for p in extra_points:
        for k, v in p.items():
            if k not in factors:
                raise ConfigError(f"extra_points: {k} is not a factor of the study")
            check_value(k, v)

    def integer(key: str, default: int, low: int) -> int:
        v = data.get(key, default)
        if isinstance(v, bool) or not isinstance(v, int) or v < low:
            raise ConfigError(f"{key}: expected an integer >= {low}, got {v!r}")
        return v

    seeds = data.get("seeds", 10)
    parse_seeds(seeds)
    return Study(study, design, factors, bases, seeds, dict(settings),
                 trajectories=integer("trajectories", 4, 1), levels=integer("levels", 4, 2),
                 samples=integer("samples", 16, 1), sample_seed=integer("sample_seed", 1, 0),
                 extra_points=tuple(extra_points), description=str(data.get("description", "")))


def load_study(path: str | Path) -> Study:
    """A spec file (a path, or a packaged one such as ``explore/naming.yaml``)."""
    source = resolve_config(path)
    data = _read_yaml(source)
    stem = source.name[:-5] if source.name.endswith(".yaml") else Path(source.name).stem
    try:
        return parse_study(data, stem)
    except ConfigError as exc:
        raise ConfigError(f"{source}: {exc}") from None


# ---------------------------------------------------------------------------------------
# the design
# ---------------------------------------------------------------------------------------
def salib_problem(study: Study) -> dict[str, Any]:
    """SALib's problem: every factor on the unit interval (mapped by ``Factor.from_unit``)."""
    keys = list(study.factors)
    return {"num_vars": len(keys), "names": keys, "bounds": [[0.0, 1.0]] * len(keys)}


def design_matrix(study: Study) -> np.ndarray:
    """The design's unit coordinates, one row per point (before the extra points).
    factorial: the grid's cells; morris: SALib's r (k + 1) trajectory points; sobol:
    Saltelli's N (k + 2) points (first and total order)."""
    problem = salib_problem(study)
    if study.design == "morris":
        from SALib.sample import morris

        return morris.sample(problem, study.trajectories, num_levels=study.levels,
                             seed=study.sample_seed)
    if study.design == "sobol":
        from SALib.sample import sobol

        return sobol.sample(problem, study.samples, calc_second_order=False,
                            seed=study.sample_seed)
    grids = [[f.to_unit(v) for v in f.factorial_values()] for f in study.factors.values()]
    return np.array(list(itertools.product(*grids)), dtype=float).reshape(-1, len(grids))


@dataclass(frozen=True)
class Point:
    study: str
    index: int
    values: dict[str, Any]      # every factor's value
    unit: tuple[float, ...]     # coordinates in the design (nan for extra points)
    extra: bool = False

    @property
    def label(self) -> str:
        return f"{self.study}-{self.index:03d}"

    @property
    def simulated(self) -> dict[str, Any]:
        return {k: v for k, v in self.values.items() if k not in ANALYSIS_KEYS}

    @property
    def analysis(self) -> dict[str, Any]:
        return {k: v for k, v in self.values.items() if k in ANALYSIS_KEYS}


def points(study: Study, defaults: Mapping[str, Any] | None = None) -> list[Point]:
    """Every point of the design, then the extra points (their missing factors at the
    default values)."""
    defaults = load_defaults() if defaults is None else defaults
    out = []
    for row in design_matrix(study):
        values = {k: f.from_unit(float(u)) for (k, f), u in zip(study.factors.items(), row,
                                                               strict=True)}
        out.append(Point(study.name, len(out), values, tuple(float(u) for u in row)))
    for extra in study.extra_points:
        values = {k: check_value(k, extra.get(k, defaults[k])) for k in study.factors}
        out.append(Point(study.name, len(out), values, (math.nan,) * len(study.factors), True))
    return out


def _game_kind(game: str) -> str:
    return {"none": "none", "category": "category"}.get(game, "naming")


def _short_hash(payload: Mapping[str, Any]) -> str:
    text = json.dumps(payload, sort_keys=True, separators=(",", ":"), default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:8]


def base_experiment(study: Study, point: Point, base: Base,
                    defaults: Mapping[str, Any] | None = None):
    """The Experiment of one point on one base (named STUDY__KEY__BASE, KEY a hash of the
    factor values that change this base's runs)."""
    defaults = dict(load_defaults() if defaults is None else defaults)
    data = dict(study.set)
    data.update({k: v for k, v in base.data.items() if k not in META_KEYS or k == "grid"})
    game = point.values.get("game", data.get("game", defaults["game"]))
    ignored = IGNORED_BY[_game_kind(game)]
    effective = {k: v for k, v in point.simulated.items() if k not in ignored}
    data.update(effective)
    grid = dict(data.pop("grid", None) or {})
    for k in effective:
        grid.pop(k, None)
    if grid:
        data["grid"] = grid
    name = f"{study.name}__{_short_hash(effective)}__{base.name}"
    data["experiment"] = name
    seeds = base.seeds if base.seeds is not None else study.seeds
    return build_experiment(data, name, seeds=seeds, defaults=defaults)


def study_plan(study: Study, defaults: Mapping[str, Any] | None = None
               ) -> tuple[list[Point], pd.DataFrame, list[RunSpec]]:
    """The points, the point -> experiment map and every run spec (shared runs once)."""
    defaults = dict(load_defaults() if defaults is None else defaults)
    pts = points(study, defaults)
    rows, specs, seen = [], [], set()
    for p in pts:
        for b in study.bases:
            exp = base_experiment(study, p, b, defaults)
            rows.append({"study": study.name, "point": p.label, "base": b.name,
                         "experiment": exp.name})
            if exp.name not in seen:
                seen.add(exp.name)
                specs += exp.run_specs()
    return pts, pd.DataFrame(rows), specs


def points_frame(study: Study, pts: Sequence[Point]) -> pd.DataFrame:
    return pd.DataFrame([{
        "study": study.name, "point": p.label, "idx": p.index, "design": study.design,
        "extra": p.extra, "factors_json": json.dumps(p.values, default=str),
        "unit_json": json.dumps([None if math.isnan(u) else u for u in p.unit]),
    } for p in pts])


def write_plan_tables(db: str | Path, study: Study, pts: Sequence[Point],
                      runs_map: pd.DataFrame) -> None:
    """``explore_points`` and ``explore_point_runs`` of this study (replaced)."""
    from abm.store import Store

    frame = points_frame(study, pts)
    with Store(db) as store:
        con = store.con
        con.execute("CREATE TABLE IF NOT EXISTS explore_points (study VARCHAR, point VARCHAR, "
                    "idx INTEGER, design VARCHAR, extra BOOLEAN, factors_json VARCHAR, "
                    "unit_json VARCHAR)")
        con.execute("CREATE TABLE IF NOT EXISTS explore_point_runs (study VARCHAR, "
                    "point VARCHAR, base VARCHAR, experiment VARCHAR)")
        con.execute("DELETE FROM explore_points WHERE study = ?", [study.name])
        con.execute("DELETE FROM explore_point_runs WHERE study = ?", [study.name])
        con.register("frame_points", frame)
        con.execute("INSERT INTO explore_points SELECT * FROM frame_points")
        con.register("frame_runs", runs_map)
        con.execute("INSERT INTO explore_point_runs SELECT study, point, base, experiment "
                    "FROM frame_runs")
        con.unregister("frame_points")
        con.unregister("frame_runs")


def run_study(study: Study, db: str | Path, workers: int = 1, dask: str | None = None,
              progress: bool = True, dask_timeout: float = 10.0,
              defaults: Mapping[str, Any] | None = None):
    """Write the plan tables, then simulate what the database lacks (resumable)."""
    from abm.sweep import sweep

    pts, runs_map, specs = study_plan(study, defaults)
    write_plan_tables(db, study, pts, runs_map)
    return sweep(specs, db, workers=workers, dask=dask, progress=progress,
                 desc=f"explore {study.name}", dask_timeout=dask_timeout)




# ---------------------------------------------------------------------------------------
# the study's runs, read back
# ---------------------------------------------------------------------------------------
STRONG, WEAK = 0.7, 0.1
DECIDED_BELOW = 0.2     # docs/model.md §13: "decided" runs have a split at convergence < 0.2
SPLIT_FROM = 0.2        # foraging: split when P_X / (P_O + P_X) >= 0.2 (§4.10)
ORIGINS = ("Cr-Un", "Cr-Co", "Re-Un", "Re-Co")
CLASSES = ("OO", "OX", "XO", "XX")
OBS_COLUMNS = ["study", "point", "observable", "game", "condition", "r0", "estimate", "lo",
               "hi", "n", "method"]


def condition_of(p_sigma: float) -> str:
    return {STRONG: "strong", WEAK: "weak"}.get(round(float(p_sigma), 6),
                                                f"p_sigma={float(p_sigma):g}")


def stored_points(store: Store, study: str) -> pd.DataFrame:
    """``explore_points`` of a study, with its factor values as columns."""
    pts = store.query("SELECT * FROM explore_points WHERE study = ? ORDER BY idx", [study])
    values = pd.DataFrame([json.loads(j) for j in pts.factors_json], index=pts.index)
    defaults = load_defaults()
    is_default = [all(v == defaults[k] for k, v in json.loads(j).items())
                  for j in pts.factors_json]
    out = pd.concat([pts, values], axis=1)
    out["is_default"] = is_default
    return out


def point_run_ids(store: Store, study: str) -> dict[str, list[str]]:
    """Point label -> the run ids of its finished runs (runs shared between points count
    for each)."""
    frame = store.query("""
        SELECT m.point, r.run_id FROM explore_point_runs m JOIN runs r USING (experiment)
        WHERE m.study = ? AND r.status = 'ok' ORDER BY m.point, r.run_id""", [study])
    return {p: list(g.run_id) for p, g in frame.groupby("point", sort=False)}


@dataclass
class StudyData:
    """Per run of a study: the runs row and the derived foraging and origin numbers."""

    runs: pd.DataFrame          # one row per run (game_kind, p_sigma, classes, ...)
    foraging: pd.DataFrame      # per foraging-only run: t_96 and the state at 12000 s
    origins: pd.DataFrame       # per naming run: the final share of robots of each origin


def study_data(store: Store, study: str) -> StudyData:
    experiments = "SELECT DISTINCT experiment FROM explore_point_runs WHERE study = $study"
    runs = store.query(f"""
        SELECT run_id, experiment, seed, game, game_kind, p_sigma, p_s, r0, n_robots, t_max,
               t_end, converged, t_conv, w_e, w_oo, w_ox, w_xo, w_xx, w_oo_t_conv,
               w_ox_t_conv, w_xo_t_conv, w_xx_t_conv, split_at_conv, t_cat_conv,
               t_word_conv, final_position_error, final_radius, record_contacts
        FROM runs WHERE status = 'ok' AND experiment IN ({experiments})
        ORDER BY run_id""", {"study": study})
    foraging = store.query(f"""
        SELECT r.run_id, r.p_sigma, r.n_robots, r.t_end,
               min(s.t) FILTER (WHERE greatest(s.n_a, s.n_b) >= 0.96 * r.n_robots) AS t_96,
               any_value(greatest(s.n_a, s.n_b)) FILTER (WHERE s.t = 12000) AS p_o_12000,
               any_value(least(s.n_a, s.n_b)) FILTER (WHERE s.t = 12000) AS p_x_12000
        FROM snapshots s JOIN runs r USING (run_id)
        WHERE r.status = 'ok' AND r.game_kind = 'none' AND r.locked = 'none'
          AND r.experiment IN ({experiments})
        GROUP BY ALL ORDER BY r.run_id""", {"study": study})
    origins = store.query(f"""
        SELECT f.run_id, f.origin || '-' || f.state AS origin, count(*) AS robots
        FROM first_words f JOIN runs r USING (run_id)
        WHERE r.status = 'ok' AND r.game_kind = 'naming' AND r.experiment IN ({experiments})
        GROUP BY ALL""", {"study": study})
    if len(origins):
        origins = origins.pivot_table(index="run_id", columns="origin", values="robots",
                                      fill_value=0)
    else:
        origins = pd.DataFrame(columns=list(ORIGINS))
    origins = origins.reindex(columns=list(ORIGINS), fill_value=0)
    naming = runs[runs.game_kind == "naming"].set_index("run_id")
    origins = origins.reindex(naming.index, fill_value=0).div(naming.n_robots, axis=0)
    return StudyData(runs, foraging, origins.reset_index())


# ---------------------------------------------------------------------------------------
# intervals: percentile bootstrap over runs (seeded), Wilson for a share of runs, KM
# ---------------------------------------------------------------------------------------
def bootstrap_indices(n: int, b: int = BOOT_B, seed: int = BOOT_SEED) -> np.ndarray:
    """The resamples of a bootstrap: ``b`` rows of ``n`` indices drawn with replacement
    (numpy's default generator seeded with ``seed``)."""
    return np.random.default_rng(seed).integers(0, n, size=(b, n))


def bootstrap_mean(values: Sequence[float], level: float = LEVEL, b: int = BOOT_B,
                   seed: int = BOOT_SEED) -> tuple[float, float, float, int]:
    """Mean of ``values`` with its percentile bootstrap interval: (estimate, lo, hi, n)."""
    a = np.asarray(values, dtype=float)
    a = a[np.isfinite(a)]
    if len(a) == 0:
        return math.nan, math.nan, math.nan, 0
    means = a[bootstrap_indices(len(a), b, seed)].mean(axis=1)
    lo, hi = np.quantile(means, [(1 - level) / 2, (1 + level) / 2])
    return float(a.mean()), float(lo), float(hi), len(a)


def bootstrap_slope(x: Sequence[float], y: Sequence[float], level: float = LEVEL,
                    b: int = BOOT_B, seed: int = BOOT_SEED) -> tuple[float, float, float, int]:
    """Least-squares slope of ``y`` on ``x`` with a percentile bootstrap interval (pairs
    resampled); nan when ``x`` takes fewer than two values."""
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    keep = np.isfinite(x) & np.isfinite(y)
    x, y = x[keep], y[keep]
    if len(x) < 3 or np.ptp(x) == 0:
        return math.nan, math.nan, math.nan, len(x)

    def slopes(xs: np.ndarray, ys: np.ndarray) -> np.ndarray:
        xm, ym = xs.mean(axis=-1, keepdims=True), ys.mean(axis=-1, keepdims=True)
        sxx = ((xs - xm) ** 2).sum(axis=-1)
        with np.errstate(invalid="ignore", divide="ignore"):
            return ((xs - xm) * (ys - ym)).sum(axis=-1) / sxx

    idx = bootstrap_indices(len(x), b, seed)
    boot = slopes(x[idx], y[idx])
    boot = boot[np.isfinite(boot)]
    lo, hi = np.quantile(boot, [(1 - level) / 2, (1 + level) / 2])
    return float(slopes(x, y)), float(lo), float(hi), len(x)


def wilson_share(x: float, n: int, level: float = LEVEL) -> tuple[float, float, float, int]:
    from analysis.stats import wilson

    iv = wilson(x, n, level)
    return iv.estimate, iv.lo, iv.hi, int(n)


def km_median_fast(durations: np.ndarray, observed: np.ndarray) -> float:
    """Kaplan-Meier median (the first time the product-limit curve is at or below 1/2;
    inf when it never is): numpy only, for bootstrap resamples."""
    order = np.lexsort((~observed, durations))
    d, e = durations[order], observed[order]
    n = len(d)
    at_risk = n - np.arange(n)
    factors = np.where(e, 1 - 1 / at_risk, 1.0)
    surv = np.cumprod(factors)
    hit = np.nonzero(e & (surv <= 0.5))[0]
    return float(d[hit[0]]) if len(hit) else math.inf


def km_median_interval(durations, observed, level: float = LEVEL
                       ) -> tuple[float, float, float, int]:
    from analysis.stats import km_median

    s = km_median(durations, observed, level)
    return s.median.estimate, s.median.lo, s.median.hi, s.n


def bootstrap_km_ratio(d1, e1, d0, e0, level: float = LEVEL, b: int = BOOT_B,
                       seed: int = BOOT_SEED) -> tuple[float, float, float, int]:
    """Ratio of two Kaplan-Meier medians (group 1 over group 0) with a percentile bootstrap
    interval (each group resampled on its own); inf where group 1's median is censored."""
    d1, e1 = np.asarray(d1, float), np.asarray(e1, bool)
    d0, e0 = np.asarray(d0, float), np.asarray(e0, bool)
    if len(d1) == 0 or len(d0) == 0:
        return math.nan, math.nan, math.nan, 0
    est = km_median_fast(d1, e1) / km_median_fast(d0, e0)
    i1 = bootstrap_indices(len(d1), b, seed)
    i0 = bootstrap_indices(len(d0), b, seed + 1)
    boot = np.array([km_median_fast(d1[a], e1[a]) / km_median_fast(d0[c], e0[c])
                     for a, c in zip(i1, i0, strict=True)])
    boot = np.where(np.isnan(boot), math.inf, boot)
    # the empirical quantiles (no interpolation, which infinite ratios would turn into nan)
    lo, hi = np.quantile(boot, [(1 - level) / 2, (1 + level) / 2], method="inverted_cdf")
    return float(est), float(lo), float(hi), len(d1) + len(d0)


# ---------------------------------------------------------------------------------------
# observables of one point
# ---------------------------------------------------------------------------------------
def class_weights(frame: pd.DataFrame, reading: str) -> pd.DataFrame:
    """The classified runs' class weights under a reading of the second letter (t2: the
    run's own w_*, which follow its second_letter_at; t_conv: w_*_t_conv)."""
    c = frame[frame.converged.fillna(False).astype(bool) & frame.w_e.notna()]
    suffix = "_t_conv" if reading == "t_conv" else ""
    return pd.DataFrame({k: c[f"w_{k.lower()}{suffix}"].astype(float).to_numpy()
                         for k in CLASSES})


def point_observables(data: StudyData, run_ids: Sequence[str], study: str, point: str,
                      reading: str = "t2") -> pd.DataFrame:
    """The tidy observables of one point, from its runs only (see OBS_COLUMNS)."""
    ids = set(run_ids)
    runs = data.runs[data.runs.run_id.isin(ids)]
    rows: list[dict] = []

    def add(observable: str, result: tuple, method: str, game: str = "", condition: str = "",
            r0: float = math.nan) -> None:
        est, lo, hi, n = result
        rows.append({"study": study, "point": point, "observable": observable, "game": game,
                     "condition": condition, "r0": r0, "estimate": est, "lo": lo, "hi": hi,
                     "n": n, "method": method})

    naming = runs[runs.game_kind == "naming"]
    for (game, p_sigma), g in naming.groupby(["game", "p_sigma"]):
        cond = condition_of(p_sigma)
        w = class_weights(g, reading)
        for k in CLASSES:
            add(f"class_{k}", bootstrap_mean(w[k]), "bootstrap", game, cond)
        add("complete_OX+XO", bootstrap_mean(w["OX"] + w["XO"]), "bootstrap", game, cond)
        done = g.converged.fillna(False).astype(bool).to_numpy()
        add("converged", wilson_share(done.sum(), len(g)), "wilson", game, cond)
        add("t_conv_median", km_median_interval(np.where(done, g.t_conv, g.t_end), done),
            "kaplan-meier", game, cond)
        split = g.split_at_conv.dropna()
        add("decided_at_conv", wilson_share(float((split < DECIDED_BELOW).sum()), len(split)),
            "wilson", game, cond)
        add("decided_at_conv_0.1", wilson_share(float((split < 0.1).sum()), len(split)),
            "wilson", game, cond)
        o = data.origins[data.origins.run_id.isin(set(g.run_id))]
        for origin in ORIGINS:
            add(f"origin_{origin}", bootstrap_mean(o[origin]), "bootstrap", game, cond)

    forage = data.foraging[data.foraging.run_id.isin(ids)]
    times: dict[str, tuple[np.ndarray, np.ndarray]] = {}
    for p_sigma, g in forage.groupby("p_sigma"):
        cond = condition_of(p_sigma)
        at = g[g.p_o_12000.notna()]
        committed = at.p_o_12000 + at.p_x_12000
        split = (at.p_x_12000 >= SPLIT_FROM * committed) & (committed > 0)
        add("split_12000", wilson_share(float(split.sum()), len(at)), "wilson", "none", cond)
        add("consensus_12000", wilson_share(float((at.p_o_12000 == at.n_robots).sum()),
                                            len(at)), "wilson", "none", cond)
        done = g.t_96.notna().to_numpy()
        d = np.where(done, g.t_96, g.t_end).astype(float)
        times[cond] = (d, done)
        add("t_decision_median", km_median_interval(d, done), "kaplan-meier", "none", cond)
    if "strong" in times and "weak" in times:
        add("t_decision_ratio_weak/strong",
            bootstrap_km_ratio(*times["weak"], *times["strong"]), "bootstrap-km", "none",
            "weak/strong")

    cat = runs[runs.game_kind == "category"]
    for r0, g in cat.groupby("r0"):
        done = g.converged.fillna(False).astype(bool).to_numpy()
        add("word_converged", wilson_share(done.sum(), len(g)), "wilson", "category", "", r0)
        add("t_word_conv_median", km_median_interval(np.where(done, g.t_word_conv, g.t_end),
                                                     done), "kaplan-meier", "category", "", r0)
        cdone = g.t_cat_conv.notna().to_numpy()
        add("t_cat_conv_median", km_median_interval(np.where(cdone, g.t_cat_conv, g.t_end),
                                                    cdone), "kaplan-meier", "category", "", r0)
        add("position_error", bootstrap_mean(g.final_position_error), "bootstrap", "category",
            "", r0)
        add("relative_radius", bootstrap_mean(g.final_radius / g.r0), "bootstrap", "category",
            "", r0)
    if len(cat):
        rel = cat.final_radius / cat.r0
        add("slope_position_error_vs_r0", bootstrap_slope(cat.r0, cat.final_position_error),
            "bootstrap", "category")
        add("slope_position_error_vs_log10_p_s",
            bootstrap_slope(np.log10(cat.p_s), cat.final_position_error), "bootstrap",
            "category")
        add("slope_relative_radius_vs_r0", bootstrap_slope(cat.r0, rel), "bootstrap",
            "category")
        add("slope_relative_radius_vs_log10_p_s", bootstrap_slope(np.log10(cat.p_s), rel),
            "bootstrap", "category")
    return pd.DataFrame(rows, columns=OBS_COLUMNS)


def quantity(frame: pd.DataFrame) -> pd.Series:
    """One name per observable and stratum: observable[|game|condition|r0=...]."""
    def name(r) -> str:
        parts = [r.observable] + [p for p in (r.game, r.condition) if p]
        if isinstance(r.r0, float) and not math.isnan(r.r0):
            parts.append(f"r0={r.r0:g}")
        return "|".join(parts)

    return frame.apply(name, axis=1) if len(frame) else pd.Series([], dtype=str)


# ---------------------------------------------------------------------------------------
# the claims of each point, on its runs only
# ---------------------------------------------------------------------------------------
@contextlib.contextmanager
def reading_subset(store: Store, run_ids: Sequence[str], reading: str = "t2") -> Iterator[Any]:
    """Like ``analysis.claims.runs_subset(store, run_ids=...)``, with the class weights read
    as ``second_letter_at = reading`` (t_conv: w_*_t_conv in place of w_*)."""
    db = store.query("SELECT current_database() AS d").d[0]
    quoted = ", ".join("'" + str(r).replace("'", "''") + "'" for r in run_ids) or "NULL"
    replace = ""
    if reading == "t_conv":
        replace = (" REPLACE (w_oo_t_conv AS w_oo, w_ox_t_conv AS w_ox, w_xo_t_conv AS w_xo, "
                   "w_xx_t_conv AS w_xx, CASE WHEN game_kind = 'naming' THEN 't_conv' ELSE "
                   "second_letter_at END AS second_letter_at)")
    store.con.execute("DROP TABLE IF EXISTS temp.runs")
    store.con.execute(f'CREATE TEMP TABLE runs AS SELECT *{replace} FROM "{db}".main.runs '
                      f"WHERE run_id IN ({quoted})")
    try:
        yield store
    finally:
        store.con.execute("DROP TABLE IF EXISTS temp.runs")


def point_claims(store: Store, run_ids: Sequence[str], reading: str = "t2") -> pd.DataFrame:
    """``analysis.claims`` on one point's runs (``evaluate_claims(store, run_ids=...)``, or
    the same under the t_conv reading of the second letter)."""
    from analysis.claims import ClaimData, evaluate, evaluate_claims

    if reading == "t2":
        return evaluate_claims(store, run_ids=list(run_ids))
    with reading_subset(store, run_ids, reading):
        return evaluate(ClaimData(store))


# ---------------------------------------------------------------------------------------
# sensitivity
# ---------------------------------------------------------------------------------------
def sensitivity(study: Study, pts: pd.DataFrame, table: pd.DataFrame) -> pd.DataFrame:
    """Per quantity and factor: Morris mu* and sigma (SALib, over the design's points),
    Sobol S1 and ST, or for a factorial the main effect (the range of the factor's
    marginal means). Rows: study, quantity, factor, measure, value. A censored median (an
    infinite estimate: more than half the runs never had the event) enters as a lower
    bound: its interval's lower end, or the largest finite value of its quantity if that is
    larger; a quantity undefined at some point is left out."""
    design = pts[~pts.extra.astype(bool)].sort_values("idx")
    factors = list(study.factors)
    table = table.assign(quantity=quantity(table))
    wide = table.pivot_table(index="point", columns="quantity", values="estimate",
                             aggfunc="first")
    wide = wide.reindex(design.point)
    lows = table.pivot_table(index="point", columns="quantity", values="lo",
                             aggfunc="first").reindex(design.point)
    rows = []
    problem = salib_problem(study)
    X = np.array([json.loads(u) for u in design.unit_json], dtype=float)
    for q in wide.columns:
        Y = wide[q].to_numpy(dtype=float)
        finite = Y[np.isfinite(Y)]
        if len(finite) and np.isposinf(Y).any():  # censored: a lower bound in its place
            low = lows[q].to_numpy(dtype=float)
            bound = np.where(np.isfinite(low), np.maximum(low, finite.max()), finite.max())
            Y = np.where(np.isposinf(Y), bound, Y)
        if not np.isfinite(Y).all() or np.ptp(Y) == 0 and study.design != "factorial":
            continue
        if study.design == "morris":
            from SALib.analyze import morris

            res = morris.analyze(problem, X, Y, num_levels=study.levels, seed=study.sample_seed)
            for i, f in enumerate(factors):
                rows += [(q, f, "mu_star", float(res["mu_star"][i])),
                         (q, f, "sigma", float(res["sigma"][i])),
                         (q, f, "mu_star_conf", float(res["mu_star_conf"][i]))]
        elif study.design == "sobol":
            from SALib.analyze import sobol

            res = sobol.analyze(problem, Y, calc_second_order=False, seed=study.sample_seed)
            for i, f in enumerate(factors):
                rows += [(q, f, "S1", float(res["S1"][i])), (q, f, "ST", float(res["ST"][i]))]
        else:
            for f in factors:
                means = pd.Series(Y).groupby(design[f].astype(str).to_numpy()).mean()
                rows.append((q, f, "effect", float(means.max() - means.min())))
    out = pd.DataFrame(rows, columns=["quantity", "factor", "measure", "value"])
    out.insert(0, "study", study.name)
    return out


def top_keys(sens: pd.DataFrame, measure: str, k: int = 2) -> pd.DataFrame:
    """Per quantity, the ``k`` factors with the largest ``measure``."""
    s = sens[sens.measure == measure].sort_values(["value", "factor"], ascending=[False, True],
                                                  kind="mergesort")
    return s.groupby("quantity").head(k)


# ---------------------------------------------------------------------------------------
# the analysis of a study: tables, figures, summary
# ---------------------------------------------------------------------------------------
KEY_QUANTITIES = (  # the figures' panels, in this order, when the study measured them
    "complete_OX+XO|spatial|strong", "complete_OX+XO|spatial|weak",
    "class_OO|spatial|strong", "class_XX|spatial|weak", "complete_OX+XO|classic|weak",
    "decided_at_conv|spatial|strong", "decided_at_conv|classic|strong",
    "t_conv_median|spatial|strong", "split_12000|none|weak", "t_decision_median|none|strong",
    "t_decision_ratio_weak/strong|none|weak/strong", "origin_Cr-Un|spatial|weak",
    "word_converged|category|r0=0.2", "word_converged|category|r0=0.4",
    "slope_position_error_vs_r0|category", "slope_relative_radius_vs_r0|category",
    "t_word_conv_median|category|r0=0.3", "position_error|category|r0=0.2")


def plan_run_ids(store: Store, study: Study) -> dict[str, list[str]]:
    """Point label -> the finished runs of its current plan (runs of the same experiment
    names made with other configurations are left out)."""
    pts, runs_map, specs = study_plan(study)
    by_exp: dict[str, list[str]] = {}
    for spec in specs:
        by_exp.setdefault(spec.experiment, []).append(spec.run_id)
    finished = set(store.query("SELECT run_id FROM runs WHERE status = 'ok' AND experiment IN "
                               "(SELECT DISTINCT experiment FROM explore_point_runs WHERE "
                               "study = ?)", [study.name]).run_id)
    out: dict[str, list[str]] = {}
    for row in runs_map.itertuples(index=False):
        out.setdefault(row.point, []).extend(r for r in by_exp[row.experiment] if r in finished)
    return out


def analyse(store: Store, study: Study, progress: bool = False
            ) -> tuple[pd.DataFrame, pd.DataFrame, pd.DataFrame, pd.DataFrame]:
    """(points, observables, claims, sensitivity) of a study, from its database."""
    from tqdm import tqdm

    pts = stored_points(store, study.name)
    ids = plan_run_ids(store, study)
    data = study_data(store, study.name)
    obs, claims = [], []
    cache: dict[tuple, pd.DataFrame] = {}
    for p in tqdm(list(pts.itertuples(index=False)), desc=f"analyse {study.name}",
                  disable=not progress, file=None):
        run_ids = ids.get(p.point, [])
        reading = json.loads(p.factors_json).get("second_letter_at", "t2")
        obs.append(point_observables(data, run_ids, study.name, p.point, reading))
        key = (tuple(sorted(run_ids)), reading)
        if key not in cache:
            cache[key] = point_claims(store, run_ids, reading)
        c = cache[key].copy()
        c.insert(0, "point", p.point)
        c.insert(0, "study", study.name)
        c["runs"] = len(run_ids)
        claims.append(c)
    table = pd.concat(obs, ignore_index=True) if obs else pd.DataFrame(columns=OBS_COLUMNS)
    claims_table = pd.concat(claims, ignore_index=True) if claims else pd.DataFrame()
    sens = sensitivity(study, pts, table)
    return pts, table, claims_table, sens


def write_tables(db: str | Path, study: str, tables: Mapping[str, pd.DataFrame]) -> None:
    """Replace this study's rows of each ``explore_*`` table."""
    from abm.store import Store

    with Store(db) as store:
        con = store.con
        for name, frame in tables.items():
            if frame is None or frame.empty:
                continue
            con.register("frame", frame)
            have = con.execute("SELECT count(*) FROM duckdb_tables() WHERE table_name = ? AND "
                               "database_name = current_database()", [name]).fetchone()[0]
            if have:
                con.execute(f"DELETE FROM {name} WHERE study = ?", [study])
                con.execute(f"INSERT INTO {name} BY NAME SELECT * FROM frame")
            else:
                con.execute(f"CREATE TABLE {name} AS SELECT * FROM frame")
            con.unregister("frame")


def draw_observables(study: Study, pts: pd.DataFrame, table: pd.DataFrame, out: Path,
                     name: str | None = None) -> Path:
    """Each key observable per point with its 95 % interval (the extra points marked)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t = table.assign(quantity=quantity(table))
    present = [q for q in KEY_QUANTITIES if q in set(t.quantity)]
    if not present:
        present = sorted(set(t.quantity))[:12]
    cols = 3
    rows = max(1, math.ceil(len(present) / cols))
    fig, axes = plt.subplots(rows, cols, figsize=(4.2 * cols, 2.8 * rows), squeeze=False)
    extra = set(pts.point[pts.extra.astype(bool) | pts.is_default.astype(bool)])
    order = list(pts.sort_values("idx").point)
    for ax, q in zip(axes.ravel(), present, strict=False):
        sel = t[t.quantity == q].set_index("point").reindex(order)
        x = np.arange(len(order))
        est, lo, hi = (sel[c].to_numpy(dtype=float) for c in ("estimate", "lo", "hi"))
        hi_plot = np.where(np.isinf(hi), np.nan, hi)
        colours = ["#d95f02" if p in extra else "#1b6ca8" for p in order]
        for xi, e, a, b, c in zip(x, est, lo, hi_plot, colours, strict=True):
            if np.isfinite(e):
                open_above = not np.isfinite(b)
                ax.errorbar(xi, e, yerr=[[max(e - a, 0) if np.isfinite(a) else 0],
                                         [max(b - e, 0) if np.isfinite(b) else 0]],
                            fmt="^" if open_above else "o", ms=3, color=c, lw=0.8)
            elif np.isposinf(e) and np.isfinite(a):  # a censored median: its lower bound
                ax.plot(xi, a, "^", ms=6, color=c, mfc="none")
        ax.set_title(q, fontsize=8)
        ax.set_xticks(x, [str(i) for i in range(len(order))], fontsize=6)
        ax.set_xlabel("point", fontsize=7)
        ax.tick_params(labelsize=7)
    for ax in axes.ravel()[len(present):]:
        ax.axis("off")
    fig.suptitle(f"{study.name}: observables per point, 95 % intervals (orange: the literal "
                 "defaults, and extra points; a filled triangle: interval open above; an open "
                 "triangle: a censored median, drawn at its lower bound)", fontsize=8)
    fig.tight_layout()
    out.mkdir(parents=True, exist_ok=True)
    path = out / f"{name or study.name + '_observables'}.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def sensitivity_measure(study: Study) -> str:
    return {"morris": "mu_star", "sobol": "ST", "factorial": "effect"}[study.design]


def draw_sensitivity(study: Study, sens: pd.DataFrame, out: Path,
                     name: str | None = None) -> Path | None:
    """A heat map: for each key quantity, each factor's Morris mu* (or Sobol ST, or
    factorial main effect) as a share of the largest factor's."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    measure = sensitivity_measure(study)
    s = sens[sens.measure == measure]
    if s.empty:
        return None
    present = [q for q in KEY_QUANTITIES if q in set(s.quantity)] or sorted(set(s.quantity))
    wide = s.pivot_table(index="quantity", columns="factor", values="value").reindex(
        index=present, columns=list(study.factors))
    norm = wide.div(wide.max(axis=1).replace(0, np.nan), axis=0)
    fig, ax = plt.subplots(figsize=(4.5 + 0.9 * len(study.factors), 1.5 + 0.33 * len(present)))
    im = ax.imshow(norm.to_numpy(dtype=float), cmap="viridis", vmin=0, vmax=1, aspect="auto")
    ax.set_xticks(range(len(norm.columns)), norm.columns, rotation=40, ha="right", fontsize=7)
    ax.set_yticks(range(len(norm.index)), norm.index, fontsize=7)
    for i in range(norm.shape[0]):
        for j in range(norm.shape[1]):
            v = wide.iloc[i, j]
            if np.isfinite(v):
                ax.text(j, i, f"{v:.2g}", ha="center", va="center", fontsize=5.5,
                        color="white" if norm.iloc[i, j] < 0.6 else "black")
    fig.colorbar(im, ax=ax, label=f"{measure} / largest {measure} of the row")
    ax.set_title(f"{study.name}: sensitivity ({measure}; numbers: {measure} in the "
                 "observable's units)", fontsize=8)
    fig.tight_layout()
    out.mkdir(parents=True, exist_ok=True)
    path = out / f"{name or study.name + '_sensitivity'}.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def claims_per_point(claims: pd.DataFrame) -> pd.DataFrame:
    """Per point: how many claims hold, fail, are inconclusive, not measured, and which
    hold (rows in the order of the points)."""
    from analysis.claims import VERDICTS

    rows = []
    for point, g in claims.groupby("point", sort=False):
        counts = g.verdict.value_counts()
        row = {"point": point, "runs": int(g.runs.iloc[0])}
        row.update({v: int(counts.get(v, 0)) for v in VERDICTS})
        row["hold"] = " ".join(g.id[g.verdict == "holds"])
        row["fail"] = " ".join(g.id[g.verdict == "does not hold"])
        rows.append(row)
    return pd.DataFrame(rows)


def _markdown(frame: pd.DataFrame) -> str:
    cols = list(frame.columns)
    lines = ["| " + " | ".join(map(str, cols)) + " |", "|" + "---|" * len(cols)]
    for r in frame.itertuples(index=False):
        lines.append("| " + " | ".join("" if (isinstance(v, float) and math.isnan(v))
                                       else (f"{v:.3g}" if isinstance(v, float) else str(v))
                                       for v in r) + " |")
    return "\n".join(lines)


def factor_text(values: Mapping[str, Any], study: Study) -> str:
    return ", ".join(f"{k}={values[k]:g}" if isinstance(values[k], float) else
                     f"{k}={values[k]}" for k in study.factors)


def write_summary(study: Study, pts: pd.DataFrame, table: pd.DataFrame,
                  claims: pd.DataFrame, sens: pd.DataFrame, out: Path,
                  figures: Sequence[Path] = ()) -> Path:
    """STUDY.md: per point its factors and the claims that hold on its runs; per
    observable the keys that move it most."""
    per = claims_per_point(claims) if len(claims) else pd.DataFrame()
    lines = [f"# Study {study.name}", "", study.description, "",
             f"Design {study.design}, {len(pts)} points, bases "
             f"{', '.join(b.name for b in study.bases)}. Every number is computed from the "
             "study's database by `analysis/explore.py`.", ""]
    for f in figures:
        if f is not None:
            lines.append(f"![{f.stem}]({os.path.relpath(f, out)})")
    lines += ["", "## Claims per point (each on its own runs)", ""]
    if len(per):
        values = {p: json.loads(j) for p, j in zip(pts.point, pts.factors_json, strict=True)}
        per = per.assign(factors=[factor_text(values[p], study) for p in per.point])
        lines.append(_markdown(per[["point", "factors", "runs", "holds", "does not hold",
                                    "inconclusive", "not measured", "hold"]]))
    measure = sensitivity_measure(study)
    top = top_keys(sens, measure, 2)
    lines += ["", f"## Which keys move which observables ({measure})", ""]
    if len(top):
        t = top.groupby("quantity").apply(
            lambda g: ", ".join(f"{f} ({v:.3g})" for f, v in zip(g.factor, g.value,
                                                                   strict=True)),
            include_groups=False).rename("largest").reset_index()
        lines.append(_markdown(t))
    path = out / f"{study.name}.md"
    out.mkdir(parents=True, exist_ok=True)
    path.write_text("\n".join(lines) + "\n")
    return path


def analyse_studies(db: str | Path, studies: Sequence[Study], out: str | Path,
                    progress: bool = True) -> list[Path]:
    """Analyse each study of ``db``: the explore_* tables, CSV files, figures, STUDY.md."""
    from abm.store import Store

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    for study in studies:
        with Store(db, read_only=True) as store:
            pts, table, claims, sens = analyse(store, study, progress)
        write_tables(db, study.name, {"explore_observables": table,
                                      "explore_claims": claims,
                                      "explore_sensitivity": sens})
        for name, frame in (("observables", table), ("claims", claims),
                            ("sensitivity", sens)):
            path = out / f"{study.name}_{name}.csv"
            frame.to_csv(path, index=False)
            paths.append(path)
        figs = [draw_observables(study, pts, table, out / "figures"),
                draw_sensitivity(study, sens, out / "figures")]
        paths += [f for f in figs if f is not None]
        paths.append(write_summary(study, pts, table, claims, sens, out, figs))
    return paths
