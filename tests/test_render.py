"""The animation of a recorded run (abm render)."""

from __future__ import annotations

import numpy as np
import pytest
from PIL import Image

from abm import cli
from abm.config import build_experiment
from abm.simulation import Simulation
from abm.store import Store
from abm.sweep import sweep
from analysis.render import word_labels


@pytest.fixture(scope="module")
def db(tmp_path_factory):
    path = tmp_path_factory.mktemp("render") / "r.duckdb"
    exp = build_experiment({"experiment": "r", "game": "spatial", "p_s": 0.002,
                            "record_trajectories": True}, "r", seeds=1)
    bare = build_experiment({"experiment": "bare", "t_max": 300.0}, "bare", seeds=1)
    sweep(exp.run_specs() + bare.run_specs(), path, progress=False)
    return path


def test_render_writes_an_animated_gif(db, tmp_path, capsys):
    out = tmp_path / "run.gif"
    assert cli.main(["render", str(db), "--out", str(out), "--start", "200", "--end", "400",
                     "--every", "10", "--range"]) == 0
    assert str(out) in capsys.readouterr().out
    image = Image.open(out)
    assert image.n_frames == 21


def test_render_errors_are_one_line_and_exit_2(db, tmp_path, capsys):
    assert cli.main(["render", str(db), "--run", "nope", "--out", str(tmp_path / "x.gif")]) == 2
    assert "no run 'nope'" in capsys.readouterr().err
    with Store(db, read_only=True) as store:
        bare = store.query("SELECT run_id FROM runs WHERE experiment = 'bare'").run_id[0]
    assert cli.main(["render", str(db), "--run", bare, "--out", str(tmp_path / "x.gif")]) == 2
    assert "no recorded trajectories" in capsys.readouterr().err
    assert cli.main(["render", str(db), "--out", str(tmp_path / "x.png")]) == 2
    assert "expected a .gif or .mp4" in capsys.readouterr().err


def test_replayed_words_match_the_games_inventories(db):
    with Store(db, read_only=True) as store:
        run = store.query("SELECT * FROM runs WHERE experiment = 'r'").iloc[0]
        labels = word_labels(store, run.run_id, int(run.n_robots), np.array([run.t_end]))
    # the run converged: every robot holds the final word alone
    assert run.converged
    assert set(labels[:, 0]) == {str(int(run.w_f))}


def test_replay_equals_the_simulations_own_inventories_midway(db):
    with Store(db, read_only=True) as store:
        run = store.query("SELECT * FROM runs WHERE experiment = 'r'").iloc[0]
        t = 0.5 * (float(run.t_warmup) + float(run.t_end))
        labels = word_labels(store, run.run_id, int(run.n_robots), np.array([t]))
    import json

    from abm.config import make_config

    sim = Simulation(make_config(json.loads(run.config_json)), int(run.seed))
    assert sim.run(until=t + 1e-6) == pytest.approx(t + 1e-6)  # the run itself, midway
    assert not sim.finished
    inventories = sim.game.inventory
    expected = ["" if not inv else (str(min(inv)) if len(inv) == 1 else
                                    f"{min(inv)}+{len(inv) - 1}") for inv in inventories]
    assert list(labels[:, 0]) == expected
