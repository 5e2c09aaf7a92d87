"""Typed, validated configuration (docs/model.md's symbols as snake-case keys).

Defaults live once, in ``configs/defaults.yaml``; this module knows each key's type and
allowed values, never its default. An experiment file overrides a few keys and may
declare a ``grid`` (lists of values to sweep) and ``seeds``. The ``configs/`` folder is
package data (``abm.configs``): a packaged experiment can be named instead of a path.
"""

from __future__ import annotations

import contextlib
import dataclasses
import difflib
import hashlib
import importlib.resources
import itertools
import json
import math
import os
import re
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from importlib.resources.abc import Traversable
from pathlib import Path
from typing import Any

import yaml

from abm.registry import BEHAVIOURS, GAMES


def config_files() -> Traversable:
    """The packaged configurations (``configs/`` in the repository, ``abm.configs``
    installed)."""
    return importlib.resources.files("abm.configs")


DEFAULTS_PATH: Traversable = (Path(os.environ["ABM_DEFAULTS"]) if os.environ.get("ABM_DEFAULTS")
                              else config_files() / "defaults.yaml")

# Limits past which a run would never finish in reasonable time or memory.
MAX_T_MAX = 1e6          # simulated seconds of one run (the paper's longest: 40000)
MAX_SNAPSHOTS = 1e6      # snapshot rows of one run: t_max / snapshot_every_s
MAX_STEPS = 1e8          # control steps of one run: t_max / tau_c
MAX_RUNS = 1_000_000     # runs of one experiment: conditions x seeds
MAX_SEED = 2**63 - 1     # seeds are stored as BIGINT
NAME_RE = re.compile(r"[A-Za-z0-9_][A-Za-z0-9_.-]{0,99}")
NAME_RULE = "letters, digits, '_', '.' and '-', not starting with '.', at most 100 characters"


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


def _optional(check, none_means: str):
    """``check``, or null (YAML ``null`` / ``~``) meaning ``none_means``."""

    def optional(key: str, value: Any) -> Any:
        if value is None:
            return None
        try:
            return check(key, value)
        except ConfigError as exc:
            raise ConfigError(f"{exc} (or null: {none_means})") from None

    return optional


def _bounded_time(key: str, value: Any) -> float:
    allowed = f"a number in (0, {MAX_T_MAX:g}] (seconds)"
    x = _as_float(key, value, allowed)
    if not 0 < x <= MAX_T_MAX:
        raise ConfigError(f"{key}: expected {allowed}, got {value!r}")
    return x




def _sources(key: str, value: Any) -> tuple[tuple[float, float, float], ...]:
    """A list of 1 to MAX_SOURCES sources, each [x, y, radius] (m)."""
    from abm.motion import MAX_SOURCES

    allowed = f"a list of 1 to {MAX_SOURCES} sources [x, y, radius]"
    if not isinstance(value, list | tuple) or not 1 <= len(value) <= MAX_SOURCES:
        raise ConfigError(f"{key}: expected {allowed}, got {value!r}")
    out = []
    for i, item in enumerate(value):
        if not isinstance(item, list | tuple) or len(item) != 3:
            raise ConfigError(f"{key}[{i}]: expected [x, y, radius], got {item!r}")
        x, y, r = (_as_float(f"{key}[{i}]", v, "numbers [x, y, radius]") for v in item)
        if r <= 0:
            raise ConfigError(f"{key}[{i}]: expected a radius > 0, got {item[2]!r}")
        out.append((x, y, r))
    return tuple(out)


_EVENT_ACTIONS = ("add", "move", "remove")


def _source_events(key: str, value: Any) -> tuple[dict[str, Any], ...]:
    """Changes of the sources during a run: a list of {t, action: add | move | remove,
    source (a letter, for move and remove), x, y, radius (for add and move)}."""
    from abm.motion import SOURCE_NAMES

    if not isinstance(value, list | tuple) or not value:
        raise ConfigError(f"{key}: expected a non-empty list of events {{t, action, ...}}, "
                          f"got {value!r}")
    out = []
    for i, event in enumerate(value):
        where = f"{key}[{i}]"
        if not isinstance(event, dict):
            raise ConfigError(f"{where}: expected a mapping {{t, action, ...}}, got {event!r}")
        action = event.get("action")
        if action not in _EVENT_ACTIONS:
            raise ConfigError(f"{where}.action: expected one of {', '.join(_EVENT_ACTIONS)}; "
                              f"got {action!r}")
        needs = {"add": ("t", "x", "y", "radius"), "move": ("t", "source", "x", "y", "radius"),
                 "remove": ("t", "source")}[action]
        extra = sorted(set(event) - set(needs) - {"action"})
        if extra:
            raise ConfigError(f"{where}: unknown field {extra[0]!r} for action {action} "
                              f"(allowed: {', '.join(needs)})")
        clean: dict[str, Any] = {"action": action}
        for field_name in needs:
            if field_name not in event:
                raise ConfigError(f"{where}.{field_name}: missing (action {action} needs "
                                  f"{', '.join(needs)})")
            v = event[field_name]
            if field_name == "source":
                if v not in SOURCE_NAMES:
                    raise ConfigError(f"{where}.source: expected a source letter "
                                      f"(A, B, ...), got {v!r}")
                clean[field_name] = v
            elif field_name in ("t", "radius"):
                clean[field_name] = _positive(f"{where}.{field_name}", v)
            else:
                clean[field_name] = _as_float(f"{where}.{field_name}", v, "a number (m)")
        out.append(clean)
    times = [e["t"] for e in out]
    if times != sorted(times):
        raise ConfigError(f"{key}: expected events in time order, got times {times}")
    return tuple(out)


def _registered(registry):
    """A check accepting the names of a plug-in registry (abm.registry)."""

    def check(key: str, value: Any) -> str:
        names = registry.names()
        if value not in names:
            raise ConfigError(f"{key}: expected one of {', '.join(names)}; got {value!r}")
        return value

    return check


_NO_NEUTRAL = object()
PAPER_N = 50  # the paper's swarm: the area per robot that arena_scale keeps


@dataclass(frozen=True)
class World:
    """The geometry a run uses (docs/model.md §1.1): area radius, source distance, side
    of the start square, the factor they were scaled by, and the robots' straight-line
    speed (``v``, times ``k`` under ``similar``)."""

    area_radius: float
    source_distance: float
    start_square: float
    factor: float
    speed: float


def world_geometry(cfg: Config) -> World:
    """``arena_scale: none``: the keys as given. ``density``: with ``k = sqrt(N / 50)``,
    the radius of the nest and of both sources and the side of the start square are
    multiplied by ``k`` (each area and the start square keep the paper's area per robot;
    the share of the swarm in each area changes, docs/model.md §1.1), and the source
    distance grows, if it must, just enough that every source
    stays at least ``d_comm`` away from the nest and from the start square:
    ``d = max(source_distance, 2 R k + d_comm, R k + start_square k / 2 + d_comm)``.
    ``similar``: the world magnified by ``k``, the source distance included, and the
    straight-line speed multiplied by ``k``, so that every travel time, every area's share
    of the swarm and its robots per square metre stay the paper's."""
    if cfg.arena_scale == "none":
        return World(cfg.area_radius, cfg.source_distance, cfg.start_square, 1.0, cfg.v)
    k = math.sqrt(cfg.n_robots / PAPER_N)
    radius = cfg.area_radius * k
    square = cfg.start_square * k
    if cfg.arena_scale == "similar":
        return World(radius, cfg.source_distance * k, square, k, cfg.v * k)
    distance = max(cfg.source_distance, 2.0 * radius + cfg.d_comm,
                   radius + square / 2.0 + cfg.d_comm)
    return World(radius, distance, square, k, cfg.v)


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
    arena_scale: str = _key(_choice("none", "density", "similar"),
                            "none: the world as given; density: nest, source radii and start "
                            "square grow with sqrt(N / 50); similar: every length and the "
                            "speed grow with sqrt(N / 50)",
                            neutral="none")
    # time
    t_max: float = _key(_bounded_time, "end of a run (s)")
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
    avoid_visit: str = _key(_choice("resume", "end"), "after an avoidance manoeuvre inside "
                            "the area a robot was heading for: resume the trip to its target "
                            "point, or end the visit where it is", neutral="resume")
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
    # beyond the paper (docs/model.md §15)
    speaker_choice: str = _key(_choice("uniform", "frequency"), "how a speaker picks a word "
                               "of its inventory: uniformly, or by its word counts",
                               neutral="uniform")
    speaker_exponent: float = _key(_nonnegative, "speaker_choice frequency: a word is said "
                                   "with probability proportional to count ** exponent",
                                   neutral=1.0)
    frequency_decay: float = _key(_nonnegative, "speaker_choice frequency: counts decay as "
                                  "exp(-frequency_decay dt), dt in s; 0: no decay",
                                  neutral=0.0)
    quorum: float = _key(_open_interval(0.0, 1.0, True), "a robot one of whose words fills "
                         "more than this share of its last quorum_window games as hearer "
                         "ignores unknown words and creates none; 1: off", neutral=1.0)
    quorum_window: int = _key(_int_at_least(1), "quorum: how many of its last games as "
                              "hearer a robot remembers", neutral=10)
    stop_at_convergence: bool = _key(_boolean, "stop the run at convergence t*")
    r0: float = _key(_positive, "category game: initial category radius (m)")
    category_match: str = _key(_choice("centre", "overlap", "r0disc"),
                               "category game: which hearer categories match a message")
    # environments that change and robots that fail (docs/model.md §16)
    sources: tuple | None = _key(_optional(_sources, "the paper's two sources"),
                                 "sources [x, y, radius] (null: A and B at -/+ source_distance)",
                                 neutral=None)
    source_capacity: float | None = _key(
        _optional(_positive, "unlimited"), "units per source; a source visit takes one "
        "(null: unlimited)", neutral=None)
    source_regrowth: float = _key(_nonnegative, "units a source regains per second, up to "
                                  "its capacity", neutral=0.0)
    source_events: tuple | None = _key(_optional(_source_events, "no change"),
                                       "sources added, moved or removed during the run",
                                       neutral=None)
    message_loss: float = _key(_probability, "probability that a broadcast or nest message "
                               "is not received", neutral=0.0)
    area_detection_noise: float = _key(_probability, "probability that a robot misses a "
                                       "source entry", neutral=0.0)
    failure_fraction: float = _key(_probability, "fraction of robots that stop for good at "
                                   "failure_at", neutral=0.0)
    failure_at: float = _key(_nonnegative, "when the failure_fraction robots stop (s)",
                             neutral=0.0)
    failure_rate: float = _key(_nonnegative, "per robot and second: rate at which working "
                               "robots stop for good", neutral=0.0)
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


def _unknown_key(key: Any) -> ConfigError:
    if not isinstance(key, str):
        return ConfigError(f"{key!r}: expected a key name (a string), got {type(key).__name__}")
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
    game = GAMES.get(values["game"])  # quorum: an option of the games that declare it
    if values["quorum"] < 1 and game.speaks and not getattr(game, "supports_quorum", False):
        raise ConfigError(
            f"quorum: expected 1 (off) with game {values['game']} (quorum sensing is an "
            f"option of the naming games), got {values['quorum']!r}"
        )
    t_max = values["t_max"]
    if values["t_warmup"] > t_max:
        raise ConfigError(
            f"t_warmup: expected a time <= t_max={t_max:g}, got {values['t_warmup']!r}"
        )
    if values["tau_c"] > t_max:
        raise ConfigError(
            f"tau_c: expected a control step <= t_max={t_max:g}, got {values['tau_c']!r}")
    if t_max / values["tau_c"] > MAX_STEPS:
        raise ConfigError(
            f"tau_c: t_max / tau_c = {t_max / values['tau_c']:.3g} control steps per run, at "
            f"most {MAX_STEPS:g}: expected tau_c >= {t_max / MAX_STEPS:g}, "
            f"got {values['tau_c']!r}")
    if t_max / values["snapshot_every_s"] > MAX_SNAPSHOTS:
        raise ConfigError(
            f"snapshot_every_s: t_max / snapshot_every_s = "
            f"{t_max / values['snapshot_every_s']:.3g} snapshots per run, at most "
            f"{MAX_SNAPSHOTS:g}: expected snapshot_every_s >= {t_max / MAX_SNAPSHOTS:g}, "
            f"got {values['snapshot_every_s']!r}")
    _check_sources(values)


def _check_sources(values: Mapping[str, Any]) -> None:
    """Sources never overlap the nest or each other, at the start or after any event; an
    event's source exists when it acts; at most MAX_SOURCES sources in all."""
    from abm.motion import MAX_SOURCES, SOURCE_NAMES

    if values["sources"]:
        discs = {SOURCE_NAMES[i]: s for i, s in enumerate(values["sources"])}
    else:
        d, r = values["source_distance"], values["area_radius"]
        discs = {"A": (-d, 0.0, r), "B": (d, 0.0, r)}
    slots = len(discs)

    def check_apart(where: str) -> None:
        items = [("nest", (0.0, 0.0, values["area_radius"]))] + sorted(discs.items())
        for i, (a, (xa, ya, ra)) in enumerate(items):
            for b, (xb, yb, rb) in items[i + 1:]:
                if math.hypot(xa - xb, ya - yb) < ra + rb:
                    raise ConfigError(f"{where}: areas {a} and {b} overlap (centres "
                                      f"{math.hypot(xa - xb, ya - yb):g} m apart, radii "
                                      f"{ra:g} + {rb:g}); areas must be disjoint discs")

    check_apart("sources" if values["sources"] else "area_radius")
    for i, event in enumerate(values["source_events"] or ()):
        where = f"source_events[{i}]"
        if event["action"] == "add":
            if slots == MAX_SOURCES:
                raise ConfigError(f"{where}: at most {MAX_SOURCES} sources in a run")
            discs[SOURCE_NAMES[slots]] = (event["x"], event["y"], event["radius"])
            slots += 1
        elif event["source"] not in discs:
            raise ConfigError(f"{where}.source: no source {event['source']!r} at "
                              f"t = {event['t']:g} (present: {', '.join(sorted(discs))})")
        elif event["action"] == "move":
            discs[event["source"]] = (event["x"], event["y"], event["radius"])
        else:
            del discs[event["source"]]
        check_apart(where)


def make_config(values: Mapping[str, Any]) -> Config:
    """Build a Config from a complete mapping of keys, validating each value."""
    missing = [k for k in CONFIG_KEYS if k not in values]
    if missing:
        raise ConfigError(f"{missing[0]}: missing key (every key must have a default)")
    checked = {k: check_value(k, v) for k, v in values.items()}
    _check_consistency(checked)
    return Config(**checked)


class _StrictLoader(yaml.SafeLoader):
    """PyYAML's safe loader, except that a key given twice in one mapping is an error."""


def _construct_unique_mapping(loader: _StrictLoader, node: yaml.MappingNode, deep: bool = False):
    seen: dict[Any, int] = {}
    for key_node, _ in node.value:
        if key_node.tag == "tag:yaml.org,2002:merge":
            continue
        key = loader.construct_object(key_node, deep=True)
        try:
            first = seen.get(key)
        except TypeError:  # a list or mapping as a key
            raise yaml.constructor.ConstructorError(
                None, None, f"a key must be a name, got {key!r}", key_node.start_mark) from None
        if first is not None:
            raise yaml.constructor.ConstructorError(
                None, None, f"duplicate key {key!r} (first given on line {first})",
                key_node.start_mark)
        seen[key] = key_node.start_mark.line + 1
    return yaml.SafeLoader.construct_mapping(loader, node, deep)


_StrictLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG,
                              _construct_unique_mapping)


def _read_yaml(path: Path | Traversable) -> dict[str, Any]:
    if not path.is_file():
        raise ConfigError(f"{path}: no such config file")
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise ConfigError(f"{path}: cannot read the config file: {exc.strerror}") from None
    if b"\0" in raw:
        raise ConfigError(f"{path}: not a text file (it holds NUL bytes): expected a YAML file")
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ConfigError(f"{path}: not UTF-8 text (invalid byte at offset {exc.start}): "
                          "expected a YAML file in UTF-8") from None
    try:
        data = yaml.load(text, Loader=_StrictLoader)  # noqa: S506 (a safe loader)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" (line {mark.line + 1}, column {mark.column + 1})" if mark else ""
        problem = getattr(exc, "problem", None) or (str(exc).splitlines() or ["error"])[0]
        raise ConfigError(f"{path}: malformed YAML{where}: {problem}") from None
    except RecursionError:
        raise ConfigError(f"{path}: malformed YAML: nested too deeply") from None
    if data is None:
        return {}
    if not isinstance(data, dict):
        raise ConfigError(f"{path}: expected a mapping of keys to values at top level")
    for key in data:
        if not isinstance(key, str):
            raise ConfigError(f"{path}: {key!r}: expected a key name (a string)")
    return data


def load_defaults(path: Path | Traversable = DEFAULTS_PATH) -> dict[str, Any]:
    data = _read_yaml(path)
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
# keys whose one value is a list: `--set sources=[[...]]` sets them, a grid sweeps them
STRUCTURED_KEYS = frozenset({"sources", "source_events"})


def parse_seeds(value: Any, key: str = "seeds") -> tuple[int, ...]:
    """Seeds as ``N`` (0..N-1), ``"A:B"`` (A..B-1) or a list of integers."""
    allowed = ("an integer N (seeds 0..N-1), 'A:B' (seeds A..B-1) or a list of distinct "
               f"integers in [0, 2^63), at most {MAX_RUNS} seeds")
    if isinstance(value, bool):
        raise ConfigError(f"{key}: expected {allowed}, got {value!r}")
    if isinstance(value, str) and value.strip().isdigit():
        value = int(value)
    if isinstance(value, str) and value.strip().startswith("["):
        try:
            value = json.loads(value)
        except ValueError:
            raise ConfigError(f"{key}: expected {allowed}, got {value!r}") from None
    if isinstance(value, int) and not isinstance(value, bool):
        if not 1 <= value <= MAX_RUNS:
            raise ConfigError(f"{key}: expected {allowed}, got {value!r}")
        return tuple(range(value))
    if isinstance(value, str):
        m = re.fullmatch(r"\s*(\d+)\s*:\s*(\d+)\s*", value)
        if (not m or int(m.group(1)) >= int(m.group(2)) or int(m.group(2)) > MAX_SEED + 1
                or int(m.group(2)) - int(m.group(1)) > MAX_RUNS):
            raise ConfigError(f"{key}: expected {allowed}, got {value!r}")
        return tuple(range(int(m.group(1)), int(m.group(2))))
    if isinstance(value, list) and 0 < len(value) <= MAX_RUNS and all(
        isinstance(s, int) and not isinstance(s, bool) and 0 <= s <= MAX_SEED for s in value
    ):
        seen: set[int] = set()
        for s in value:
            if s in seen:
                raise ConfigError(f"{key}: seed {s} is listed twice; each seed once")
            seen.add(s)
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


_JSON_NUMBER = re.compile(r"-?(0|[1-9]\d*)(\.\d+)?([eE][+-]?\d+)?")


def parse_value(raw: str, what: str, bare_lists: bool = False) -> Any:
    """A command-line value, read strictly: a JSON number, list, "string", true, false or
    null; anything else is the text itself (so 0012 stays '0012' and no stays 'no'). A
    value that starts like a list but is not one is an error. With ``bare_lists``, a list
    may also hold bare words: [classic, spatial]."""
    text = raw.strip()
    if text in ("true", "false", "null"):
        return json.loads(text)
    if _JSON_NUMBER.fullmatch(text):
        number = json.loads(text)
        return number if math.isfinite(number) else raw
    if text.startswith('"'):
        with contextlib.suppress(ValueError):
            value = json.loads(text)
            if isinstance(value, str):
                return value
    if text.startswith("["):
        try:
            return json.loads(text)
        except (ValueError, RecursionError):
            if bare_lists and text.endswith("]") and "[" not in text[1:-1]:
                inner = text[1:-1].strip()
                return [parse_value(p, what) for p in inner.split(",")] if inner else []
            raise ConfigError(f"{what}: {raw!r} starts like a list but is not a valid JSON "
                              "list, e.g. [0.7, 0.1]") from None
    return raw


def parse_override(text: str) -> tuple[str, Any]:
    """``key=value`` from the command line, read by ``parse_value`` (0.5, true, [1, 2],
    classic, [classic, spatial])."""
    if "=" not in text:
        raise ConfigError(f"--set {text}: expected key=value")
    key, raw = text.split("=", 1)
    key = key.strip()
    return key, parse_value(raw, f"--set {key}", bare_lists=True) if raw.strip() else None


def check_name(value: Any, key: str = "experiment") -> str:
    """An experiment name, safe as a file name: letters, digits, _ . - (no leading dot)."""
    if not isinstance(value, str) or not NAME_RE.fullmatch(value):
        raise ConfigError(f"{key}: expected a name of {NAME_RULE}, got {value!r}")
    return value


def _grid_values(key: str, options: list, where: str) -> tuple[Any, ...]:
    values = tuple(check_value(key, o) for o in options)
    for i, v in enumerate(values):
        if v in values[:i]:
            raise ConfigError(f"{where}: the value {options[i]!r} is listed twice; each value "
                              "once (a duplicate would simulate the same runs twice)")
    return values


def build_experiment(
    data: Mapping[str, Any],
    name: str,
    overrides: Iterable[tuple[str, Any]] = (),
    seeds: Any = None,
    defaults: Mapping[str, Any] | None = None,
) -> Experiment:
    """Resolve an experiment mapping (as read from YAML) against the defaults."""
    values = dict(load_defaults() if defaults is None else defaults)
    name = check_name(data["experiment"]) if "experiment" in data else check_name(
        name, "experiment (from the file name; or give experiment: NAME)")
    description = data.get("description")
    if description is not None and not isinstance(description, str):
        raise ConfigError(f"description: expected a text, got {description!r}")
    grid: dict[str, tuple[Any, ...]] = {}
    raw_grid = data.get("grid")
    if raw_grid is None:
        raw_grid = {}
    if not isinstance(raw_grid, dict):
        raise ConfigError("grid: expected a mapping of keys to lists of values")
    for key, options in raw_grid.items():
        if key not in _CHECKS:
            raise _unknown_key(key)
        if not isinstance(options, list) or not options:
            raise ConfigError(f"grid.{key}: expected a non-empty list of values, got {options!r}")
        grid[key] = _grid_values(key, options, f"grid.{key}")
    for key, value in data.items():
        if key in META_KEYS:
            continue
        values[key] = check_value(key, value)
    for key, value in overrides:
        if isinstance(value, list) and key not in STRUCTURED_KEYS:
            if key not in _CHECKS:
                raise _unknown_key(key)
            if not value:
                raise ConfigError(f"--set {key}: expected a non-empty list of values")
            grid[key] = _grid_values(key, value, f"--set {key}")
        else:
            values[key] = check_value(key, value)
            grid.pop(key, None)
    base = make_config(values)
    seed_value = seeds if seeds is not None else data.get("seeds", 1)
    seed_list = parse_seeds(seed_value, "--seeds" if seeds is not None else "seeds")
    n_conditions = math.prod(len(v) for v in grid.values())
    if n_conditions * len(seed_list) > MAX_RUNS:
        raise ConfigError(f"grid: {n_conditions} conditions x {len(seed_list)} seeds = "
                          f"{n_conditions * len(seed_list)} runs; at most {MAX_RUNS}")
    for cfg_values in itertools.product(*grid.values()):  # validate every grid point now
        _check_consistency({**base.to_dict(), **dict(zip(grid, cfg_values, strict=True))})
    return Experiment(
        name=name,
        base=base,
        grid=grid,
        seeds=seed_list,
        description=description or "",
    )


NOT_EXPERIMENTS = ("profiles", "explore")
PROFILE_DEFAULT = "default"


def profile_names() -> list[str]:
    """The packaged profiles (``configs/profiles/NAME.yaml``), and ``default`` (the literal
    defaults, nothing applied)."""
    folder = config_files() / "profiles"
    names = [e.name[:-5] for e in folder.iterdir() if e.name.endswith(".yaml")] \
        if folder.is_dir() else []
    return sorted({PROFILE_DEFAULT, *names})


def load_profile(name: str | None) -> dict[str, Any]:
    """A profile's keys, validated: a mapping of config keys applied over the defaults and
    before an experiment file's keys (docs/model.md, "Profiles"). None or ``default``: the
    literal defaults (an empty mapping)."""
    if name is None or name == PROFILE_DEFAULT:
        return {}
    if not isinstance(name, str) or not NAME_RE.fullmatch(name) or name not in profile_names():
        raise ConfigError(f"--profile {name}: no such profile (known: "
                          f"{', '.join(profile_names())})")
    source = config_files() / "profiles" / f"{name}.yaml"
    data = _read_yaml(source)
    try:
        return {key: check_value(key, value) for key, value in data.items()}
    except ConfigError as exc:
        raise ConfigError(f"profiles/{name}.yaml: {exc}") from None


def profile_defaults(name: str | None) -> dict[str, Any]:
    """The defaults with a profile applied (``build_experiment``'s ``defaults``)."""
    return {**load_defaults(), **load_profile(name)}


def packaged_experiments() -> dict[str, list[str]]:
    """Experiment name -> the packaged files of that name (paths relative to configs/)."""
    found: dict[str, list[str]] = {}

    def walk(folder: Traversable, prefix: str) -> None:
        for entry in sorted(folder.iterdir(), key=lambda e: e.name):
            if entry.is_dir() and not entry.name.startswith((".", "__")):
                if not prefix and entry.name in NOT_EXPERIMENTS:
                    continue  # profiles and study specs are no experiments
                walk(entry, f"{prefix}{entry.name}/")
            elif entry.name.endswith(".yaml") and f"{prefix}{entry.name}" != "defaults.yaml":
                found.setdefault(entry.name[:-5], []).append(f"{prefix}{entry.name}")

    walk(config_files(), "")
    return found


def packaged_config(relative: str) -> Traversable:
    """One packaged file by its path relative to configs/ (e.g. 'paper/nss_end.yaml')."""
    node = config_files()
    for part in relative.split("/"):
        node = node / part
    return node


def resolve_config(text: str | Path) -> Path | Traversable:
    """A config file: an existing path wins; else a packaged experiment of that name
    (``NAME`` or ``NAME.yaml``, looked up in every folder of configs/)."""
    if not isinstance(text, str | Path) and hasattr(text, "read_bytes"):
        return text  # already a packaged file
    path = Path(text)
    if path.exists():
        return path
    name = str(text)
    if name.endswith(".yaml"):
        name = name[:-5]
    if "/" in name or os.sep in name or not name:
        relative = Path(str(text)).as_posix()
        if not relative.startswith(("/", "../")) and "/../" not in relative:
            packaged = packaged_config(relative)  # a path inside the packaged configs/
            if packaged.is_file():
                return packaged
        raise ConfigError(f"{text}: no such config file")
    known = packaged_experiments()
    if name in known:
        if len(known[name]) > 1:
            raise ConfigError(f"{text}: ambiguous experiment name, packaged as "
                              f"{', '.join(known[name])}: give one of these paths")
        return packaged_config(known[name][0])
    close = difflib.get_close_matches(name, list(known), n=4, cutoff=0.5)
    hint = f"; close names: {', '.join(close)}" if close else ""
    raise ConfigError(f"{text}: no such config file or packaged experiment{hint} "
                      "(abm config --list lists them)")


def load_experiment(
    path: str | Path,
    overrides: Iterable[tuple[str, Any]] = (),
    seeds: Any = None,
    profile: str | None = None,
) -> Experiment:
    """Read an experiment YAML file (a path, or the name of a packaged experiment); every
    error is a ConfigError naming its key. Keys apply in the order defaults < ``profile``
    < the file < ``overrides`` (``--set``)."""
    defaults = profile_defaults(profile) if profile is not None else None
    source = resolve_config(path)
    data = _read_yaml(source)
    if not data:
        raise ConfigError(f"{source}: empty config: expected at least 'experiment: NAME' "
                          "(an empty file would silently run the whole default experiment)")
    stem = source.name[:-5] if source.name.endswith(".yaml") else Path(source.name).stem
    try:
        return build_experiment(data, stem, overrides, seeds, defaults)
    except ConfigError as exc:
        raise ConfigError(f"{source}: {exc}") from None
