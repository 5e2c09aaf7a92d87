"""Typed, validated configuration (docs/model.md's symbols as snake-case keys).

Defaults live once, in ``configs/defaults.yaml``; this module knows each key's type and
allowed values, never its default. An experiment file overrides a few keys and may
declare a ``grid`` (lists of values to sweep) and ``seeds``.
"""

from __future__ import annotations

import dataclasses
import difflib
import hashlib
import itertools
import json
import math
import os
import re
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from abm.registry import BEHAVIOURS, GAMES

REPO_ROOT = Path(__file__).resolve().parent.parent
DEFAULTS_PATH = Path(os.environ.get("ABM_DEFAULTS", REPO_ROOT / "configs" / "defaults.yaml"))


class ConfigError(ValueError):
    """Bad configuration input; the message is one line naming the key and what is allowed."""


# ---------------------------------------------------------------------------------------
# checks: each returns the normalised value or raises ConfigError(key: allowed, got ...)
# ---------------------------------------------------------------------------------------
_FLOAT_RE = re.compile(r"^[+-]?(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?$")


def _as_float(key: str, value: Any, allowed: str) -> float:
    if isinstance(value, bool):
        raise ConfigError(f"{key}: expected {allowed}, got {value!r}")
    if isinstance(value, str) and _FLOAT_RE.match(value.strip()):
        value = float(value)  # PyYAML reads '1e4' as a string
    if not isinstance(value, int | float) or not math.isfinite(value):
        raise ConfigError(f"{key}: expected {allowed}, got {value!r}")
    return float(value)


def _probability(key: str, value: Any) -> float:
    allowed = "a probability in [0, 1]"
    x = _as_float(key, value, allowed)
    if not 0.0 <= x <= 1.0:
        raise ConfigError(f"{key}: expected {allowed}, got {value!r}")
    return x


def _nonnegative(key: str, value: Any) -> float:
    allowed = "a number >= 0"
    x = _as_float(key, value, allowed)
    if x < 0:
        raise ConfigError(f"{key}: expected {allowed}, got {value!r}")
    return x


def _positive(key: str, value: Any) -> float:
    allowed = "a number > 0"
    x = _as_float(key, value, allowed)
    if x <= 0:
        raise ConfigError(f"{key}: expected {allowed}, got {value!r}")
    return x


def _int_at_least(low: int):
    def check(key: str, value: Any) -> int:
        allowed = f"an integer >= {low}"
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise ConfigError(f"{key}: expected {allowed}, got {value!r}")
        if isinstance(value, float) and not value.is_integer():
            raise ConfigError(f"{key}: expected {allowed}, got {value!r}")
        if int(value) < low:
            raise ConfigError(f"{key}: expected {allowed}, got {value!r}")
        return int(value)

    return check


def _boolean(key: str, value: Any) -> bool:
    if not isinstance(value, bool):
        raise ConfigError(f"{key}: expected true or false, got {value!r}")
    return value


def _choice(*options: str):
    def check(key: str, value: Any) -> str:
        if value not in options:
            raise ConfigError(f"{key}: expected one of {', '.join(options)}; got {value!r}")
        return value

    return check


def _open_interval(low: float, high: float, high_closed: bool = False):
    def check(key: str, value: Any) -> float:
        bracket = "]" if high_closed else ")"
        allowed = f"a number in ({low:g}, {high:g}{bracket}"
        x = _as_float(key, value, allowed)
        if not (low < x and (x <= high if high_closed else x < high)):
            raise ConfigError(f"{key}: expected {allowed}, got {value!r}")
        return x

    return check


def _registered(registry):
    """A check accepting the names of a plug-in registry (abm.registry)."""

    def check(key: str, value: Any) -> str:
        names = registry.names()
        if value not in names:
            raise ConfigError(f"{key}: expected one of {', '.join(names)}; got {value!r}")
        return value

    return check


_NO_NEUTRAL = object()
PAPER_N = 50  # the paper's swarm: the density that arena_scale: density keeps


@dataclass(frozen=True)
class World:
    """The geometry a run uses (docs/model.md §1.1): area radius, source distance, side
    of the start square, and the factor they were scaled by."""

    area_radius: float
    source_distance: float
    start_square: float
    factor: float


def world_geometry(cfg: Config) -> World:
    """``arena_scale: none``: the keys as given. ``density``: with ``k = sqrt(N / 50)``,
    the radius of the nest and of both sources and the side of the start square are
    multiplied by ``k`` (the robots per unit area in each area and at the start stay the
    paper's), and the source distance grows, if it must, just enough that every source
    stays at least ``d_comm`` away from the nest and from the start square:
    ``d = max(source_distance, 2 R k + d_comm, R k + start_square k / 2 + d_comm)``."""
    if cfg.arena_scale == "none":
        return World(cfg.area_radius, cfg.source_distance, cfg.start_square, 1.0)
    k = math.sqrt(cfg.n_robots / PAPER_N)
    radius = cfg.area_radius * k
    square = cfg.start_square * k
    distance = max(cfg.source_distance, 2.0 * radius + cfg.d_comm,
                   radius + square / 2.0 + cfg.d_comm)
    return World(radius, distance, square, k)


def _key(check, doc: str, neutral: Any = _NO_NEUTRAL):
    """A configuration key: its check and documentation. ``neutral`` is given for keys
    added after runs were first stored: the value that keeps the behaviour the engine had
    before the key existed. A key at its neutral value is left out of the run id, so that
    adding an option renames no stored run."""
    return field(metadata={"check": check, "doc": doc, "neutral": neutral})


@dataclass(frozen=True)
class Config:
    """One fully resolved simulation configuration (every key of defaults.yaml)."""

    # swarm and world (docs/model.md §1, §2)
    n_robots: int = _key(_int_at_least(1), "N, number of robots")
    area_radius: float = _key(_positive, "R, radius of nest and sources (m)")
    source_distance: float = _key(_positive, "d, nest to source centre distance (m)")
    v: float = _key(_positive, "straight-line speed (m/s)")
    wheel_base: float = _key(_positive, "L; rotation speed omega = 2 v / L")
    body_radius: float = _key(_nonnegative, "robot body radius, for collision avoidance (m)")
    d_comm: float = _key(_nonnegative, "d_I, communication range (m)")
    tau_c: float = _key(_positive, "control step (s)")
    start_square: float = _key(_nonnegative, "side of the starting square around the nest (m)")
    arena_scale: str = _key(_choice("none", "density"), "none: the world as given; density: "
                            "nest, source radii and start square grow with sqrt(N / 50)",
                            neutral="none")
    # time
    t_max: float = _key(_positive, "end of a run (s)")
    t_warmup: float = _key(_nonnegative, "blind warm-up walk (s)")
    # exploration
    crw_rho: float = _key(_open_interval(-1.0, 1.0), "wrapped Cauchy concentration rho")
    crw_sigma: float = _key(_positive, "scale of the run durations |X| (s)")
    crw_alpha: float = _key(_open_interval(0.0, 2.0, True), "stability index of X (2 = Gaussian)")
    p_return: float = _key(_probability, "per-step probability to start homing")
    # decisions
    p_rho: float = _key(_probability, "recruitment probability P_rho")
    p_sigma: float = _key(_probability, "cross-inhibition probability P_sigma")
    p_alpha: float = _key(_probability, "per-step abandonment probability P_alpha")
    interaction: str = _key(_choice("per_visit", "per_step"), "nest interaction scheme")
    p_read: float = _key(_probability, "per_visit: probability to read a message")
    visit: str = _key(_choice("uniform", "depth"), "visit geometry")
    nest_dwell_s: float = _key(_nonnegative, "mean pause of a committed robot at its nest "
                               "point (s); 0: no pause", neutral=0.0)
    sender_anywhere: bool = _key(_boolean, "a reader in the nest also reads robots outside it "
                                 "within d_comm (false: senders inside the nest only)",
                                 neutral=False)
    # collision avoidance
    avoidance: bool = _key(_boolean, "collision avoidance on/off")
    avoid_gap: float = _key(_nonnegative, "avoidance distance = 2 body_radius + avoid_gap (m)")
    avoid_straight_s: float = _key(_nonnegative, "straight travel after an avoidance turn (s)")
    # language game
    behaviour: str = _key(_registered(BEHAVIOURS), "foraging behaviour plug-in",
                          neutral="foraging")
    game: str = _key(_registered(GAMES), "language game plug-in")
    p_s: float = _key(_probability, "per-step speaking probability P_s")
    hear_while_speaking: bool = _key(_boolean, "may a speaker hear in the same step")
    uncommitted_play: str = _key(_choice("speak_hear", "hear", "none"),
                                 "whether uncommitted robots speak and hear",
                                 neutral="speak_hear")
    second_letter_at: str = _key(_choice("t2", "t_conv"), "the instant whose selected source "
                                 "classes the second-last word", neutral="t2")
    stop_at_convergence: bool = _key(_boolean, "stop the run at convergence t*")
    r0: float = _key(_positive, "category game: initial category radius (m)")
    category_match: str = _key(_choice("centre", "overlap", "r0disc"),
                               "category game: which hearer categories match a message")
    # locked populations
    locked: str = _key(_choice("none", "committed", "exploring"), "locked populations")
    locked_p: int = _key(_int_at_least(0), "locked committed: |P_A| = locked_p")
    # records
    snapshot_every_s: float = _key(_positive, "snapshot period (s)")
    record_trajectories: bool = _key(_boolean, "write the segments table")
    record_contacts: bool = _key(_boolean, "write the contacts table")

    # ------------------------------------------------------------------ derived values
    @property
    def omega(self) -> float:
        """Rotation speed in place, 2 v / L (rad/s)."""
        return 2.0 * self.v / self.wheel_base

    @property
    def avoid_distance(self) -> float:
        return 2.0 * self.body_radius + self.avoid_gap

    @property
    def world(self) -> World:
        """The world's geometry after option ``arena_scale`` (docs/model.md §1.1)."""
        return world_geometry(self)

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)

    def replace(self, **changes: Any) -> Config:
        return make_config({**self.to_dict(), **changes})


CONFIG_KEYS: tuple[str, ...] = tuple(f.name for f in dataclasses.fields(Config))
KEY_DOCS: dict[str, str] = {f.name: f.metadata["doc"] for f in dataclasses.fields(Config)}
_CHECKS = {f.name: f.metadata["check"] for f in dataclasses.fields(Config)}
NEUTRAL: dict[str, Any] = {f.name: f.metadata["neutral"] for f in dataclasses.fields(Config)
                           if f.metadata["neutral"] is not _NO_NEUTRAL}


def _unknown_key(key: str) -> ConfigError:
    close = difflib.get_close_matches(key, CONFIG_KEYS, n=1)
    hint = f"; did you mean {close[0]!r}?" if close else ""
    return ConfigError(f"{key}: unknown key{hint} (allowed keys: those of configs/defaults.yaml)")


def check_value(key: str, value: Any) -> Any:
    """Validate one value for one key; returns it normalised."""
    if key not in _CHECKS:
        raise _unknown_key(key)
    return _CHECKS[key](key, value)


def _check_consistency(values: Mapping[str, Any]) -> None:
    if values["locked"] == "committed" and values["locked_p"] > values["n_robots"]:
        raise ConfigError(
            f"locked_p: expected an integer in [0, n_robots={values['n_robots']}], "
            f"got {values['locked_p']!r}"
        )
    if values["t_warmup"] > values["t_max"]:
        raise ConfigError(
            f"t_warmup: expected a time <= t_max={values['t_max']:g}, got {values['t_warmup']!r}"
        )


def make_config(values: Mapping[str, Any]) -> Config:
    """Build a Config from a complete mapping of keys, validating each value."""
    missing = [k for k in CONFIG_KEYS if k not in values]
    if missing:
        raise ConfigError(f"{missing[0]}: missing key (every key must have a default)")
    checked = {k: check_value(k, v) for k, v in values.items()}
    _check_consistency(checked)
    return Config(**checked)


def _read_yaml(path: Path) -> dict[str, Any]:
    if not path.is_file():
        raise ConfigError(f"{path}: no such config file")
    try:
        data = yaml.safe_load(path.read_text())
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" (line {mark.line + 1}, column {mark.column + 1})" if mark else ""
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        raise ConfigError(f"{path}: malformed YAML{where}: {problem}") from None
    if data is None:
        return {}
    if not isinstance(data, dict):
        raise ConfigError(f"{path}: expected a mapping of keys to values at top level")
    return data


def load_defaults(path: Path = DEFAULTS_PATH) -> dict[str, Any]:
    data = _read_yaml(Path(path))
    for key in data:
        if key not in _CHECKS:
            raise _unknown_key(key)
    return data


def default_config() -> Config:
    return make_config(load_defaults())


# ---------------------------------------------------------------------------------------
# experiments: overrides + grid + seeds
# ---------------------------------------------------------------------------------------
META_KEYS = ("experiment", "description", "seeds", "grid")


def parse_seeds(value: Any, key: str = "seeds") -> tuple[int, ...]:
    """Seeds as ``N`` (0..N-1), ``"A:B"`` (A..B-1) or a list of integers."""
    allowed = "an integer N (seeds 0..N-1), 'A:B' (seeds A..B-1) or a list of integers >= 0"
    if isinstance(value, bool):
        raise ConfigError(f"{key}: expected {allowed}, got {value!r}")
    if isinstance(value, str) and value.strip().isdigit():
        value = int(value)
    if isinstance(value, str) and value.strip().startswith("["):
        try:
            value = yaml.safe_load(value)
        except yaml.YAMLError:
            raise ConfigError(f"{key}: expected {allowed}, got {value!r}") from None
    if isinstance(value, int) and not isinstance(value, bool):
        if value < 1:
            raise ConfigError(f"{key}: expected {allowed}, got {value!r}")
        return tuple(range(value))
    if isinstance(value, str):
        m = re.fullmatch(r"\s*(\d+)\s*:\s*(\d+)\s*", value)
        if not m or int(m.group(1)) >= int(m.group(2)):
            raise ConfigError(f"{key}: expected {allowed}, got {value!r}")
        return tuple(range(int(m.group(1)), int(m.group(2))))
    if isinstance(value, list) and value and all(
        isinstance(s, int) and not isinstance(s, bool) and s >= 0 for s in value
    ):
        return tuple(value)
    raise ConfigError(f"{key}: expected {allowed}, got {value!r}")


@dataclass(frozen=True)
class RunSpec:
    """One run to simulate: a resolved config, a seed, and its stable id."""

    experiment: str
    config: Config
    seed: int
    swept: tuple[str, ...] = ()

    @property
    def run_id(self) -> str:
        return run_id(self.experiment, self.config, self.seed)


def identity(config: Config) -> dict[str, Any]:
    """The configuration as it enters the run id: keys at their neutral value left out."""
    return {k: v for k, v in config.to_dict().items()
            if not (k in NEUTRAL and v == NEUTRAL[k])}


def run_id(experiment: str, config: Config, seed: int) -> str:
    """A stable hash of the experiment name, the resolved config and the seed."""
    payload = json.dumps(
        {"experiment": experiment, "config": identity(config), "seed": seed},
        sort_keys=True,
        separators=(",", ":"),
    )
    return hashlib.sha256(payload.encode()).hexdigest()[:16]


@dataclass(frozen=True)
class Experiment:
    """A base config, a grid of swept keys and a set of seeds."""

    name: str
    base: Config
    grid: dict[str, tuple[Any, ...]]
    seeds: tuple[int, ...]
    description: str = ""

    def conditions(self) -> list[Config]:
        """Every point of the grid, in file order (cartesian product)."""
        if not self.grid:
            return [self.base]
        keys = list(self.grid)
        configs = []
        for combo in itertools.product(*(self.grid[k] for k in keys)):
            configs.append(self.base.replace(**dict(zip(keys, combo, strict=True))))
        return configs

    def run_specs(self) -> list[RunSpec]:
        swept = tuple(self.grid)
        return [
            RunSpec(self.name, cfg, seed, swept) for cfg in self.conditions() for seed in self.seeds
        ]


def parse_override(text: str) -> tuple[str, Any]:
    """``key=value`` from the command line; the value is read as YAML (0.5, true, [1, 2])."""
    if "=" not in text:
        raise ConfigError(f"--set {text}: expected key=value")
    key, raw = text.split("=", 1)
    key = key.strip()
    try:
        value = yaml.safe_load(raw) if raw.strip() else None
    except yaml.YAMLError:
        raise ConfigError(f"--set {key}: cannot read value {raw!r}") from None
    return key, value


def build_experiment(
    data: Mapping[str, Any],
    name: str,
    overrides: Iterable[tuple[str, Any]] = (),
    seeds: Any = None,
    defaults: Mapping[str, Any] | None = None,
) -> Experiment:
    """Resolve an experiment mapping (as read from YAML) against the defaults."""
    values = dict(load_defaults() if defaults is None else defaults)
    grid: dict[str, tuple[Any, ...]] = {}
    raw_grid = data.get("grid") or {}
    if not isinstance(raw_grid, dict):
        raise ConfigError("grid: expected a mapping of keys to lists of values")
    for key, options in raw_grid.items():
        if key not in _CHECKS:
            raise _unknown_key(key)
        if not isinstance(options, list) or not options:
            raise ConfigError(f"grid.{key}: expected a non-empty list of values, got {options!r}")
        grid[key] = tuple(check_value(key, o) for o in options)
    for key, value in data.items():
        if key in META_KEYS:
            continue
        values[key] = check_value(key, value)
    for key, value in overrides:
        if isinstance(value, list):
            if key not in _CHECKS:
                raise _unknown_key(key)
            if not value:
                raise ConfigError(f"--set {key}: expected a non-empty list of values")
            grid[key] = tuple(check_value(key, o) for o in value)
        else:
            values[key] = check_value(key, value)
            grid.pop(key, None)
    base = make_config(values)
    for cfg_values in itertools.product(*grid.values()):  # validate every grid point now
        _check_consistency({**base.to_dict(), **dict(zip(grid, cfg_values, strict=True))})
    seed_value = seeds if seeds is not None else data.get("seeds", 1)
    return Experiment(
        name=str(data.get("experiment") or name),
        base=base,
        grid=grid,
        seeds=parse_seeds(seed_value, "--seeds" if seeds is not None else "seeds"),
        description=str(data.get("description") or ""),
    )


def load_experiment(
    path: str | Path,
    overrides: Iterable[tuple[str, Any]] = (),
    seeds: Any = None,
) -> Experiment:
    """Read an experiment YAML file; every error is a ConfigError naming its key."""
    path = Path(path)
    data = _read_yaml(path)
    try:
        return build_experiment(data, path.stem, overrides, seeds)
    except ConfigError as exc:
        raise ConfigError(f"{path}: {exc}") from None
