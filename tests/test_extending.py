"""The worked examples of docs/extending.md, executed as written: a new language game and
a new foraging behaviour, each registered once and selected by the configuration."""

from __future__ import annotations

import re
import types
from pathlib import Path

import numpy as np
import pytest

from abm.behaviour import Decision
from abm.config import ConfigError, default_config
from abm.registry import BEHAVIOURS, GAMES
from abm.simulation import Simulation, run

DOC = (Path(__file__).resolve().parent.parent / "docs" / "extending.md").read_text()


def example(name: str) -> types.ModuleType:
    """Execute the code block of docs/extending.md headed ``# example: NAME``."""
    blocks = re.findall(r"```python\n# example: ([^\n]+)\n(.*?)```", DOC, flags=re.S)
    code = dict(blocks)[name]
    module = types.ModuleType(f"extending_{name.replace(' ', '_')}")
    exec(compile(code, f"docs/extending.md ({name})", "exec"), module.__dict__)
    return module


def test_a_plugin_is_unknown_until_registered_then_selectable():
    with pytest.raises(ConfigError, match="game: expected one of"):
        default_config().replace(game="no_such_game")
    example("recency game")
    assert "recency" in GAMES.names()
    assert default_config().replace(game="recency").game == "recency"


def test_the_recency_game_speaks_the_word_each_speaker_acquired_last():
    example("recency game")
    result = run(default_config().replace(game="recency", p_s=0.002, t_max=3000.0), 1)
    tables = {k: v.to_pandas() for k, v in result.tables.items()}
    games, words = tables["games"], tables["words"]
    assert result.summary["game_kind"] == "naming" and len(games) > 300
    # each robot's acquisitions: words it created, words it heard (added or collapsed to)
    acquired = {}
    for row in words.itertuples():
        acquired.setdefault(row.creator, []).append((row.t_created, 0, row.word))
    for row in games.itertuples():
        acquired.setdefault(row.hearer, []).append((row.t, 1, row.word))
    for lst in acquired.values():
        lst.sort()
    multi = 0
    for row in games.itertuples():
        history = [(t, w) for t, heard, w in acquired[row.speaker]
                   if t < row.t or (t == row.t and not heard)]
        assert history[-1][1] == row.word
        multi += len({w for _, w in history}) > 1
    assert multi > 100  # speakers that knew several words: a uniform pick would differ


def test_the_fixed_return_behaviour_turns_home_exactly_after_the_mean_trip():
    example("fixed return")
    assert "fixed_return" in BEHAVIOURS.names()
    cfg = default_config().replace(behaviour="fixed_return", t_max=2000.0)
    sim = Simulation(cfg, 2)
    seen, decide = [], sim.behaviour.decide

    def spy(r, kind, t, data):
        plan = decide(r, kind, t, data)
        seen.append((r, kind, t, int(sim.swarm.state[r])))  # the state it leaves with
        return plan

    sim.behaviour.decide = spy
    sim.run()
    trip = round(1.0 / cfg.p_return) * cfg.tau_c  # 50 s
    first = [t for r, kind, t, _ in seen if kind == Decision.HOMING]
    assert len(first) > 30
    last_arrival: dict[int, float] = {}
    checked = 0
    for r, kind, t, state in seen:
        if kind in (Decision.NEST_ARRIVAL, Decision.ABANDON) and state == 0:
            last_arrival[r] = t  # a new exploration trip starts here
        elif kind == Decision.HOMING:
            start = last_arrival.get(r, cfg.t_warmup)
            assert trip - cfg.tau_c < t - start <= trip + 1e-9
            checked += 1
    assert checked == len(first)
    # the default behaviour's trips are geometric: they would fail the check above
    default = [t for r, kind, t, _ in seen if kind == Decision.HOMING and t < 300]
    assert np.allclose(default, 250.0)


def test_plugins_named_in_abm_plugins_reach_spawned_workers(tmp_path):
    """A sweep on two spawned workers runs a game defined outside the package."""
    import os
    import subprocess
    import sys

    blocks = dict(re.findall(r"```python\n# example: ([^\n]+)\n(.*?)```", DOC, flags=re.S))
    (tmp_path / "mylab_games.py").write_text(blocks["recency game"])
    (tmp_path / "exp.yaml").write_text("experiment: plug\ngame: recency\np_s: 0.002\n"
                                       "t_max: 600.0\nseeds: 2\n")
    env = {**os.environ, "ABM_PLUGINS": "mylab_games",
           "PYTHONPATH": os.pathsep.join([str(tmp_path), os.environ.get("PYTHONPATH", "")])}
    db = tmp_path / "p.duckdb"
    done = subprocess.run([sys.executable, "-m", "abm.cli", "run", str(tmp_path / "exp.yaml"),
                           "--workers", "2", "--db", str(db), "--quiet"],
                          env=env, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    from abm.store import Store

    with Store(db, read_only=True) as store:
        runs = store.query("SELECT game, status, game_kind FROM runs")
    assert list(runs.status) == ["ok", "ok"] and set(runs.game) == {"recency"}
    assert set(runs.game_kind) == {"naming"}
