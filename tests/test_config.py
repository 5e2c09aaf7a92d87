"""Configuration: defaults, experiments, grids, and every kind of bad input."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

from abm import cli
from abm.config import (
    CONFIG_KEYS,
    DEFAULTS_PATH,
    ConfigError,
    default_config,
    load_experiment,
    run_id,
)
from abm.store import schema_columns

REPO = Path(__file__).resolve().parent.parent


def test_defaults_hold_every_key_once_with_the_model_values():
    data = yaml.safe_load(DEFAULTS_PATH.read_text())
    assert set(data) == set(CONFIG_KEYS)
    cfg = default_config()
    assert cfg.n_robots == 50 and cfg.d_comm == 0.2 and cfg.tau_c == 0.1
    assert cfg.omega == pytest.approx(3.77, abs=0.01)
    assert (cfg.p_rho, cfg.p_sigma, cfg.p_return, cfg.p_read) == (0.7, 0.7, 0.002, 0.3)
    assert (cfg.interaction, cfg.visit, cfg.game) == ("per_visit", "uniform", "none")


def test_every_config_key_is_a_column_of_runs():
    columns = {name for name, _ in schema_columns()["runs"]}
    assert set(CONFIG_KEYS) <= columns


def test_experiment_grid_and_seeds_expand_to_stable_run_ids(tmp_path):
    path = tmp_path / "exp.yaml"
    path.write_text("experiment: e\nseeds: '3:5'\np_rho: 0.5\ngrid:\n  p_sigma: [0.7, 0.1]\n")
    exp = load_experiment(path)
    specs = exp.run_specs()
    assert [(s.config.p_sigma, s.seed) for s in specs] == [(0.7, 3), (0.7, 4), (0.1, 3), (0.1, 4)]
    assert all(s.config.p_rho == 0.5 for s in specs)
    assert len({s.run_id for s in specs}) == 4
    again = load_experiment(path).run_specs()
    assert [s.run_id for s in specs] == [s.run_id for s in again]
    # --set overrides; a list value on the command line sweeps that key
    exp2 = load_experiment(path, overrides=[("p_s", [0.001, 0.002]), ("p_sigma", 0.3)],
                           seeds=2)
    assert len(exp2.run_specs()) == 4 and set(exp2.grid) == {"p_s"}
    assert exp2.base.p_sigma == 0.3
    assert run_id("e", specs[0].config, 3) == specs[0].run_id


BAD_INPUTS = [
    ("p_rhoo: 0.5\n", "p_rhoo: unknown key; did you mean 'p_rho'?"),
    ("n_robots: fifty\n", "n_robots: expected an integer >= 1, got 'fifty'"),
    ("n_robots: 0\n", "n_robots: expected an integer >= 1, got 0"),
    ("n_robots: 2.5\n", "n_robots: expected an integer >= 1, got 2.5"),
    ("p_rho: 1.5\n", "p_rho: expected a probability in [0, 1], got 1.5"),
    ("p_sigma: -0.1\n", "p_sigma: expected a probability in [0, 1], got -0.1"),
    ("t_max: -5\n", "t_max: expected a number in (0, 1e+06] (seconds), got -5"),
    ("t_warmup: -1\n", "t_warmup: expected a number >= 0, got -1"),
    ("interaction: sometimes\n", "interaction: expected one of per_visit, per_step; got"),
    ("game: chess\n", "game: expected one of none, category, classic, spatial; got 'chess'"),
    ("record_contacts: maybe\n", "record_contacts: expected true or false, got 'maybe'"),
    ("grid:\n  p_s: 0.1\n", "grid.p_s: expected a non-empty list of values"),
    ("grid:\n  p_s: [0.1, 2]\n", "p_s: expected a probability in [0, 1], got 2"),
    ("seeds: -3\n", "seeds: expected an integer N"),
    ("p_rho: [0.5\n", "malformed YAML (line 2, column 1)"),
    ("- a\n- b\n", "expected a mapping of keys to values at top level"),
]


@pytest.mark.parametrize("text,message", BAD_INPUTS)
def test_bad_input_names_the_key_exits_2_and_writes_nothing(tmp_path, capsys, text, message):
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    db = tmp_path / "out" / "bad.duckdb"
    code = cli.main(["run", str(path), "--db", str(db), "--quiet"])
    err = capsys.readouterr().err
    assert code == 2
    assert message in err
    assert len(err.strip().splitlines()) == 1
    assert not db.exists() and not db.parent.exists()


@pytest.mark.parametrize("args,message", [
    (["--set", "p_read=2"], "p_read: expected a probability in [0, 1], got 2"),
    (["--set", "nope=1"], "nope: unknown key"),
    (["--set", "p_read"], "--set p_read: expected key=value"),
    (["--seeds", "5:2"], "--seeds: expected an integer N"),
    (["--workers", "0"], "--workers: expected an integer in [1, 512], got 0"),
])
def test_bad_command_line_overrides_exit_2(tmp_path, capsys, args, message):
    db = tmp_path / "x.duckdb"
    code = cli.main(["run", str(REPO / "configs" / "demo.yaml"), "--db", str(db), "--quiet", *args])
    assert code == 2
    assert message in capsys.readouterr().err
    assert not db.exists()


def test_missing_file_exits_2_from_the_console_script(tmp_path):
    proc = subprocess.run(
        [sys.executable, "-m", "abm.cli", "run", str(tmp_path / "nope.yaml"), "--quiet"],
        capture_output=True, text=True, cwd=tmp_path,
    )
    assert proc.returncode == 2
    assert "nope.yaml: no such config file" in proc.stderr
    assert not (tmp_path / "results").exists()


def test_config_error_is_a_value_error_with_one_line():
    with pytest.raises(ConfigError) as info:
        default_config().replace(p_s=3)
    assert "\n" not in str(info.value)


# ---------------------------------------------------------------------------------------
# arena_scale (docs/model.md §1.1)
# ---------------------------------------------------------------------------------------
def test_arena_scale_none_keeps_the_world_and_the_run_ids():
    from abm.config import identity

    cfg = default_config()
    assert cfg.arena_scale == "none"
    assert "arena_scale" not in identity(cfg)  # neutral: stored run ids do not change
    w = cfg.replace(n_robots=5000).world
    assert (w.area_radius, w.source_distance, w.start_square) == (0.3, 2.5, 0.8)
    with pytest.raises(ConfigError, match="arena_scale"):
        cfg.replace(arena_scale="area")


@pytest.mark.parametrize("n, radius, distance", [(50, 0.3, 2.5), (200, 0.6, 2.5),
                                                 (1000, 1.3416, 3.3305), (5000, 3.0, 7.2),
                                                 (10000, 4.2426, 10.0995)])
def test_density_scaling_keeps_the_density_and_parts_the_areas(n, radius, distance):
    cfg = default_config().replace(n_robots=n, arena_scale="density")
    w = cfg.world
    assert w.area_radius == pytest.approx(radius, abs=1e-4)
    assert w.source_distance == pytest.approx(distance, abs=1e-4)
    # robots per area as at N = 50, in the areas and in the start square
    assert n / w.area_radius**2 == pytest.approx(50 / 0.3**2)
    assert n / w.start_square**2 == pytest.approx(50 / 0.8**2)
    # sources at least d_comm from the nest and from the start square
    assert w.source_distance - 2 * w.area_radius >= cfg.d_comm - 1e-12
    assert w.source_distance - w.area_radius - w.start_square / 2 >= cfg.d_comm - 1e-12


@pytest.mark.parametrize("n", [50, 200, 1000, 5000])
def test_similar_scaling_magnifies_every_length_and_the_speed(n):
    cfg = default_config().replace(n_robots=n, arena_scale="similar")
    k = (n / 50) ** 0.5
    w = cfg.world
    assert (w.area_radius, w.source_distance, w.start_square, w.factor, w.speed) == \
        pytest.approx((0.3 * k, 2.5 * k, 0.8 * k, k, 0.1 * k))
    assert cfg.v == 0.1 and cfg.omega == pytest.approx(2 * 0.1 / cfg.wheel_base)
    assert default_config().replace(n_robots=n, arena_scale="density").world.speed == 0.1


def _area_densities(scale: str, n: int) -> tuple[float, float, float]:
    """Mean robots per m² in the nest and in the sources after warm-up, and games per
    robot-second, of one 3000 s run of the spatial game."""
    import math

    from abm.simulation import run

    cfg = default_config().replace(n_robots=n, arena_scale=scale, game="spatial", p_s=0.001,
                                   stop_at_convergence=False, t_max=3000.0)
    tables = run(cfg, 0).tables
    snap = tables["snapshots"].to_pandas()
    snap = snap[snap.t >= cfg.t_warmup]
    area = math.pi * cfg.world.area_radius**2
    games = tables["games"].num_rows / (n * (cfg.t_max - cfg.t_warmup))
    return snap.n_in_nest.mean() / area, snap.n_in_sources.mean() / (2 * area), games


def test_similar_scaling_keeps_the_papers_crowding_where_density_scaling_does_not():
    """N = 450 (k = 3) against N = 50, one seed each: under similar the nest's robots per
    m² stay within 10 % (measured 1 %; over 3 seeds 21.3 to 22.5 at N = 50, 21.9 to 22.5
    at 450) and the sources' within 30 % (they vary more from seed to seed, 6.0 to 7.2);
    under density the nest holds more than twice the robots per m² (x2.9 measured) and a
    robot plays more than twice the games per second (x3.8). Games per robot-second under
    similar follow the share of committed robots, which varies from seed to seed, so they
    are not compared here."""
    nest50, sources50, games50 = _area_densities("similar", 50)
    nest, sources, _ = _area_densities("similar", 450)
    assert nest == pytest.approx(nest50, rel=0.1)
    assert sources == pytest.approx(sources50, rel=0.3)
    crowded, _, crowded_games = _area_densities("density", 450)
    assert crowded > 2 * nest50 and crowded_games > 2 * games50


def test_a_scaled_run_places_its_robots_in_the_scaled_square():
    from abm.simulation import Simulation

    cfg = default_config().replace(n_robots=800, arena_scale="density", t_max=300.0)
    sim = Simulation(cfg, 0)
    x, y, _ = sim.place_robots()
    half = cfg.world.start_square / 2
    assert np.abs(x).max() <= half and np.abs(y).max() <= half
    assert np.abs(x).max() > 0.9 * half  # spread over the whole scaled square
    assert sim.arena.radius == pytest.approx(0.3 * 4.0)
    assert sim.arena.centres[2, 0] == pytest.approx(cfg.world.source_distance)
