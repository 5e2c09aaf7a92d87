"""Bad input of every kind: one line naming the field and what is allowed, exit code 2, and
nothing written; never a traceback. Ends with a property test over random configs and
flags (the reliability issue's fuzz suite)."""

from __future__ import annotations

import hashlib
import os
import subprocess
import sys
import time
from pathlib import Path

import duckdb
import pyarrow as pa
import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from abm import cli
from abm.config import CONFIG_KEYS, load_defaults, parse_value
from abm.store import Store
from abm.sweep import sweep

REPO = Path(__file__).resolve().parent.parent


def short_config(path: Path, text: str = "") -> Path:
    path.write_text("experiment: short\nt_max: 300\n" + text)
    return path


def files_under(folder: Path) -> set[Path]:
    return {p for p in folder.rglob("*")}


def fails_cleanly(capsys, argv: list[str], message: str) -> str:
    """Runs the command in-process: exit 2, one line on stderr containing ``message``."""
    code = cli.main(argv)
    captured = capsys.readouterr()
    assert code == 2, (captured.out, captured.err)
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1, lines
    assert lines[0].startswith("abm: error: ") and message in lines[0], lines[0]
    assert "Traceback" not in captured.err
    return lines[0]


def digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


@pytest.fixture(scope="module")
def small_db(tmp_path_factory) -> Path:
    db = tmp_path_factory.mktemp("bad") / "small.duckdb"
    assert cli.main(["run", "nss_end", "--db", str(db), "--quiet", "--seeds", "1",
                     "--set", "t_max=300"]) == 0
    return db


# ---------------------------------------------------------------------------------------
# data loss and foreign files
# ---------------------------------------------------------------------------------------
def test_replace_keeps_finished_runs_of_the_same_configuration(tmp_path, capsys):
    config = short_config(tmp_path / "c.yaml", "seeds: 6\n")
    db = tmp_path / "x.duckdb"
    assert cli.main(["run", str(config), "--db", str(db), "--quiet"]) == 0
    capsys.readouterr()
    assert cli.main(["run", str(config), "--seeds", "0:2", "--db", str(db), "--quiet",
                     "--replace"]) == 0
    out, err = capsys.readouterr()
    assert "replaced" not in err and "warning" not in err
    assert "0 runs written, 2 already in the database" in out
    with Store(db, read_only=True) as store:
        assert sorted(store.query("SELECT seed FROM runs").seed) == [0, 1, 2, 3, 4, 5]
    # without --replace nothing is mislabelled either
    assert cli.main(["run", str(config), "--seeds", "3", "--db", str(db), "--quiet"]) == 0
    assert "warning" not in capsys.readouterr().err
    # a changed configuration is stale: said so, with the right reason, and replaced
    short_config(config, "seeds: 2\np_rho: 0.5\n")
    assert cli.main(["run", str(config), "--db", str(db), "--quiet"]) == 0
    err = capsys.readouterr().err
    assert "holds 6 runs of these experiments: 6 made with configurations that the " \
           "current files no longer produce; they are kept" in err
    assert cli.main(["run", str(config), "--db", str(db), "--quiet", "--replace"]) == 0
    assert "replaced 6 runs" in capsys.readouterr().err
    with Store(db, read_only=True) as store:
        assert store.query("SELECT DISTINCT p_rho FROM runs").p_rho.tolist() == [0.5]


def foreign_database(path: Path, seed_column: str = "Seed") -> Path:
    con = duckdb.connect(str(path))
    con.execute(f'CREATE TABLE runs (id INTEGER, "{seed_column}" INTEGER, note VARCHAR)')
    con.execute("INSERT INTO runs VALUES (1, 7, 'theirs')")
    con.close()
    return path


def tables_of(path: Path) -> list[tuple]:
    con = duckdb.connect(str(path), read_only=True)
    try:
        return con.execute("SELECT table_name, column_name FROM duckdb_columns() "
                           "WHERE schema_name = 'main' ORDER BY ALL").fetchall()
    finally:
        con.close()


@pytest.mark.parametrize("seed_column", ["Seed", "seed_value"])
def test_a_foreign_database_is_refused_and_left_unchanged(tmp_path, capsys, seed_column):
    db = foreign_database(tmp_path / "theirs.duckdb", seed_column)
    before, columns = digest(db), tables_of(db)
    for argv in (["query", str(db), "-e", "SELECT count(*) FROM runs"],
                 ["summary", str(db)],
                 ["run", str(short_config(tmp_path / "c.yaml")), "--db", str(db), "--quiet"],
                 ["run", str(tmp_path / "c.yaml"), "--db", str(db), "--dry-run"]):
        fails_cleanly(capsys, argv, "not a database of this project")
    assert digest(db) == before and tables_of(db) == columns
    # and every later query still sees the file as it was
    con = duckdb.connect(str(db), read_only=True)
    assert con.execute("SELECT note FROM runs").fetchall() == [("theirs",)]
    con.close()


def legacy_database(path: Path, extra: str = "") -> Path:
    """A project file written before abm_schema existed (runs has the identity columns)."""
    con = duckdb.connect(str(path))
    con.execute("CREATE TABLE runs (run_id VARCHAR PRIMARY KEY, experiment VARCHAR, seed BIGINT, "
                f"status VARCHAR, config_json VARCHAR, n_a_end INTEGER{extra})")
    con.execute("INSERT INTO runs (run_id, experiment, seed, status, config_json, n_a_end) "
                "VALUES ('r1', 'old', 0, 'ok', '{}', 50)")
    con.close()
    return path


def test_a_legacy_project_file_is_read_as_it_is_and_migrated_only_for_writing(tmp_path, capsys):
    db = legacy_database(tmp_path / "old.duckdb")
    before, columns = digest(db), tables_of(db)
    assert cli.main(["query", str(db), "--csv", "-e", "SELECT run_id, n_a_end FROM runs"]) == 0
    assert capsys.readouterr().out.splitlines() == ["run_id,n_a_end", "r1,50"]
    assert digest(db) == before and tables_of(db) == columns  # a read never writes
    with Store(db) as store:  # opened for writing: migrated
        assert store.query("SELECT version FROM abm_schema").version.tolist() == [2]
        assert "games" in set(store.query("SELECT table_name FROM duckdb_tables()").table_name)
        assert store.query("SELECT run_id, n_a_end FROM runs").values.tolist() == [["r1", 50]]


def test_a_failed_migration_leaves_the_file_unchanged(tmp_path, capsys):
    # a legacy file whose t_end column is spelled T_END: adding "t_end" collides with it
    db = legacy_database(tmp_path / "odd.duckdb", ', "T_END" VARCHAR, "Wall_S" VARCHAR')
    columns = tables_of(db)
    config = short_config(tmp_path / "c.yaml")
    line = fails_cleanly(capsys, ["run", str(config), "--db", str(db), "--quiet"],
                         "cannot bring the database up to date, left unchanged")
    assert "Traceback" not in line
    assert tables_of(db) == columns
    assert cli.main(["query", str(db), "-e", "SELECT count(*) AS n FROM runs"]) == 0
    assert capsys.readouterr().out.split() == ["n", "1"]


# ---------------------------------------------------------------------------------------
# one line and exit 2
# ---------------------------------------------------------------------------------------
@pytest.mark.parametrize("argv,message", [
    (["-e", ""], "-e: empty SQL"),
    (["-e", "   "], "-e: empty SQL"),
    (["-e", "SELECT $e AS e", "-p", "e=[1"], "-p e: '[1' starts like a list but is not"),
    (["-e", "SELECT 1", "-p", "x=1"], "-p x: the query has no such parameter"),
    (["-e", "SELECT $a", "-p", "a=1", "-p", "a=2"], "-p a: given twice"),
    (["-e", "SELECT 1", "-p", "=1"], "expected NAME=VALUE"),
    (["-e", "SELECT 1", "--max-rows", "0"], "--max-rows: expected an integer >= 1"),
    (["-e", "SELECT nope"], "query failed"),
])
def test_query_errors_are_one_line(small_db, capsys, argv, message):
    fails_cleanly(capsys, ["query", str(small_db), *argv], message)


@pytest.mark.parametrize("content,message", [
    (b"\x00\x01\x02\xff\xfe binary", "not a text file"),
    (b"experiment: caf\xe9\nt_max: 300\n", "not UTF-8 text"),
    (b"\x89PNG\r\n\x1a\n", "not UTF-8 text"),
])
def test_a_binary_or_non_utf8_config_is_one_line(tmp_path, capsys, content, message):
    path = tmp_path / "bad.yaml"
    path.write_bytes(content)
    fails_cleanly(capsys, ["config", str(path)], message)
    fails_cleanly(capsys, ["run", str(path), "--db", str(tmp_path / "x.duckdb")], message)
    assert files_under(tmp_path) == {path}


@pytest.mark.parametrize("argv,message", [
    (["--every", "0"], "--every: expected simulated seconds per frame > 0, got 0"),
    (["--every", "-5"], "--every: expected simulated seconds per frame > 0, got -5"),
    (["--every", "nan"], "--every: expected simulated seconds per frame > 0"),
    (["--fps", "0"], "--fps: expected an integer in [1, 100], got 0"),
    (["--start", "inf"], "--start: expected a finite time"),
])
def test_render_arguments_are_checked_first(small_db, tmp_path, capsys, argv, message):
    out = tmp_path / "r.gif"
    fails_cleanly(capsys, ["render", str(small_db), "--out", str(out), *argv], message)
    assert not out.exists()


def test_render_refuses_an_endless_animation(tmp_path, capsys):
    db = tmp_path / "r.duckdb"
    config = short_config(tmp_path / "c.yaml", "record_trajectories: true\n")
    assert cli.main(["run", str(config), "--db", str(db), "--quiet"]) == 0
    capsys.readouterr()
    fails_cleanly(capsys, ["render", str(db), "--out", str(tmp_path / "r.gif"), "--every",
                           "1e-6"], "--every: ")


@pytest.mark.parametrize("address", ["foo", "tcp://", "http://127.0.0.1:8786",
                                     "tcp://127.0.0.1:99999", "tcp://a b:1"])
def test_a_malformed_dask_address_is_one_line(tmp_path, capsys, address):
    config = short_config(tmp_path / "c.yaml")
    fails_cleanly(capsys, ["run", str(config), "--db", str(tmp_path / "x.duckdb"),
                           "--dask", address], "--dask")
    fails_cleanly(capsys, ["paper", "--out", str(tmp_path / "p"), "--dask", address], "--dask")
    assert files_under(tmp_path) == {config}


def test_an_unreachable_scheduler_is_one_line_after_a_bounded_wait(tmp_path, capsys):
    config = short_config(tmp_path / "c.yaml")
    db = tmp_path / "x.duckdb"
    started = time.monotonic()  # the option, in this process
    fails_cleanly(capsys, ["run", str(config), "--db", str(db), "--dask", "tcp://127.0.0.1:9",
                           "--dask-timeout", "1"], "no Dask scheduler answered within 1 s")
    assert 1 <= time.monotonic() - started < 20
    # the variable, in a process of its own: every line it prints is seen
    argv = [sys.executable, "-m", "abm.cli", "run", str(config), "--db", str(db), "--quiet",
            "--dask", "tcp://127.0.0.1:9"]
    env = {**os.environ, "ABM_DASK_TIMEOUT": "2"}
    proc = subprocess.run(argv, capture_output=True, text=True, cwd=tmp_path, env=env,
                          timeout=60)
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, lines
    assert "no Dask scheduler answered within 2 s" in lines[0]
    assert files_under(tmp_path) == {config}  # not even the database


# ---------------------------------------------------------------------------------------
# nonsense accepted silently before
# ---------------------------------------------------------------------------------------
@pytest.mark.parametrize("text,message", [
    ("t_max: 1e300\n", "t_max: expected a number in (0, 1e+06]"),
    ("t_max: .inf\n", "t_max: expected a number in (0, 1e+06]"),
    ("snapshot_every_s: 1e-7\n", "snapshot_every_s: t_max / snapshot_every_s = 3e+09 snapshots"),
    ("tau_c: 1e-7\n", "tau_c: t_max / tau_c = 3e+09 control steps"),
    ("area_radius: 2\n", "area_radius: areas nest and A overlap"),
    ("grid:\n  area_radius: [0.3, 1.3]\n", "area_radius: areas nest and A overlap"),
    ("tau_c: 500\n", "tau_c: expected a control step <= t_max=300"),
    ("p_rho: 0.5\np_sigma: 0.1\np_rho: 0.6\n", "duplicate key 'p_rho' (first given on line 3)"),
    ("grid:\n  p_s: [0.1]\n  p_s: [0.2]\n", "duplicate key 'p_s'"),
    ("seeds: [1, 1]\n", "seeds: seed 1 is listed twice"),
    ("seeds: 10000000000\n", "seeds: expected an integer N"),
    ("grid:\n  p_sigma: [0.7, 0.70]\n", "grid.p_sigma: the value 0.7 is listed twice"),
    ("grid:\n  n_robots: [10, 10.0]\n", "grid.n_robots: the value 10.0 is listed twice"),
    ("experiment: ../../x\n", "experiment: expected a name of letters, digits"),
    ("experiment: .hidden\n", "experiment: expected a name"),
    ("experiment: a/b\n", "experiment: expected a name"),
    ("experiment: 12\n", "experiment: expected a name"),
    ("grid: 0\n", "grid: expected a mapping"),
    ("1: 2\n", "1: expected a key name (a string)"),
    ("description: [1]\n", "description: expected a text"),
    ("? [a, b]\n: 1\n", "a key must be a name"),
])
def test_nonsense_in_a_config_is_refused(tmp_path, capsys, text, message):
    path = tmp_path / "n.yaml"
    # each case starts from a valid short experiment, then adds its nonsense
    head = "" if text.startswith(("experiment", "t_max")) else "t_max: 300\n"
    if not text.startswith("experiment"):
        head = "experiment: n\n" + head
    path.write_text(head + text)
    fails_cleanly(capsys, ["run", str(path), "--db", str(tmp_path / "o" / "x.duckdb")], message)
    fails_cleanly(capsys, ["run", str(path), "--dry-run"], message)
    assert files_under(tmp_path) == {path}


def test_an_empty_config_is_an_error(tmp_path, capsys):
    for text in ("", "# only a comment\n", "{}\n"):
        path = tmp_path / "empty.yaml"
        path.write_text(text)
        fails_cleanly(capsys, ["run", str(path), "--db", str(tmp_path / "o.duckdb")],
                      "empty config: expected at least 'experiment: NAME'")
    assert files_under(tmp_path) == {path}


def test_a_bad_file_name_needs_an_experiment_name(tmp_path, capsys):
    path = tmp_path / ".odd name.yaml"
    path.write_text("t_max: 300\n")
    fails_cleanly(capsys, ["config", str(path)], "experiment (from the file name")


def test_the_default_database_stays_in_results(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "sub").mkdir()
    path = tmp_path / "sub" / "x.yaml"
    path.write_text("experiment: ../../escape\nt_max: 300\n")
    fails_cleanly(capsys, ["run", str(path)], "experiment: expected a name")
    assert files_under(tmp_path) == {tmp_path / "sub", path}


@pytest.mark.parametrize("argv,message", [
    (["--seeds", "[1,1]"], "--seeds: seed 1 is listed twice"),
    (["--seeds", "[1,"], "--seeds: expected an integer N"),
    (["--seeds", "[1.5]"], "--seeds: expected an integer N"),
    (["--set", "p_sigma=[0.7,0.7]"], "--set p_sigma: the value 0.7 is listed twice"),
    (["--set", "p_sigma=[0.7"], "--set p_sigma: '[0.7' starts like a list"),
    (["--set", "n_robots=0012"], "n_robots: expected an integer >= 1, got '0012'"),
    (["--set", "avoidance=no"], "avoidance: expected true or false, got 'no'"),
    (["--workers", "0"], "--workers: expected an integer in [1, 512], got 0"),
    (["--dask-timeout", "0"], "--dask-timeout: expected a finite number > 0"),
    (["--db", ""], "--db: expected a database file"),
])
def test_nonsense_on_the_command_line_is_refused(tmp_path, capsys, argv, message):
    config = short_config(tmp_path / "c.yaml")
    db_args = [] if "--db" in argv else ["--db", str(tmp_path / "o" / "x.duckdb")]
    fails_cleanly(capsys, ["run", str(config), *db_args, *argv], message)
    assert files_under(tmp_path) == {config}


def test_paper_refuses_zero_workers(tmp_path, capsys):
    out = tmp_path / "paper"
    fails_cleanly(capsys, ["paper", "--workers", "0", "--out", str(out)],
                  "--workers: expected an integer in [1, 512], got 0")
    assert not out.exists()


def test_duplicate_specs_are_simulated_once(tmp_path):
    from abm.config import build_experiment

    specs = build_experiment({"experiment": "d", "t_max": 300.0}, "d", seeds=2).run_specs()
    report = sweep(specs + specs[:1], tmp_path / "d.duckdb", progress=False)
    assert (report.total, report.done, report.duplicates) == (2, 2, 1)


def test_command_line_values_are_read_strictly():
    assert parse_value("0012", "-p x") == "0012"
    assert parse_value("no", "-p x") == "no"
    assert parse_value("12", "-p x") == 12 and parse_value("-1.5e3", "-p x") == -1500.0
    assert parse_value("[1, 2.5, \"a\"]", "-p x") == [1, 2.5, "a"]
    assert parse_value("true", "-p x") is True and parse_value("null", "-p x") is None
    assert parse_value('"1e5"', "-p x") == "1e5"  # a quoted value stays a string
    assert parse_value("1e999", "-p x") == "1e999"  # no infinity from a run id
    assert parse_value("2024-01-01", "-p x") == "2024-01-01"


def test_an_all_digit_run_id_finds_its_contacts(tmp_path, capsys):
    db = tmp_path / "c.duckdb"
    with Store(db) as store:  # a run whose id happens to be all digits, with contacts
        store.write_run({
            "runs": pa.table({"run_id": ["0012345678901234"], "experiment": ["e"], "seed": [0],
                              "status": ["ok"], "config_json": ["{}"]}),
            "contacts": pa.table({"run_id": ["0012345678901234"], "robot_i": [1],
                                  "robot_j": [2], "t_start": [10.0], "t_end": [12.5],
                                  "state_i": ["A"], "state_j": ["A"], "in_nest_i": [True],
                                  "in_nest_j": [True]})})
    for run_id in ("0012345678901234", "12345"):
        assert cli.main(["query", str(db), "contacts_of_run.sql", "--csv",
                         "-p", f"run_id={run_id}"]) == 0
        out = capsys.readouterr().out.splitlines()
        assert len(out) == (2 if run_id.startswith("00") else 1), out
    assert cli.main(["query", str(db), "games_between_populations.sql", "-p", "run_id=0012%"]) == 0


def test_dollar_signs_in_strings_and_comments_are_no_parameters(small_db, capsys):
    sql = ("SELECT '$x' AS a, \"$y\" AS b, $$ $z $$ AS c, $t$ $w $t$ AS d, $n AS n "
           "-- $comment\n /* $block */ FROM (SELECT 1 AS \"$y\")")
    assert cli.sql_parameter_names(sql) == {"n"}
    assert cli.main(["query", str(small_db), "--csv", "-e", sql, "-p", "n=3"]) == 0
    assert capsys.readouterr().out.splitlines()[1] == "$x,1, $z , $w ,3"
    assert cli.sql_parameter_names("SELECT 'it''s $a' || $b, x$c FROM t") == {"b"}


# ---------------------------------------------------------------------------------------
# the fuzz suite: random configs and flags never give a traceback
# ---------------------------------------------------------------------------------------
DEFAULTS = load_defaults()
scalars = st.one_of(
    st.none(), st.booleans(), st.integers(-10**6, 10**12),
    st.floats(allow_nan=True, allow_infinity=True), st.text(max_size=12),
    st.sampled_from(["classic", "spatial", "none", "per_step", "depth", "1e4", "0:3", "[1,"]),
)
values = st.one_of(scalars, st.lists(scalars, max_size=4),
                   st.dictionaries(st.text(max_size=5), scalars, max_size=2))
keys = st.one_of(st.sampled_from(CONFIG_KEYS + ("experiment", "seeds", "grid",
                                                "description")), st.text(max_size=10))
plausible = st.fixed_dictionaries(
    {"experiment": st.sampled_from(["fz", "f.z-1", "../x", ".h", ""])},
    optional={"t_max": st.sampled_from([300, 300.0, "300", 1e300, -1, 0]),
              "seeds": st.one_of(st.integers(-2, 3), st.sampled_from(["0:2", "2:1", "[0, 0]",
                                                                      [0, 1], [1, 1], "x"])),
              "grid": st.dictionaries(st.sampled_from(["p_sigma", "p_s", "n_robots", "nope"]),
                                      st.lists(scalars, max_size=3), max_size=2)})
mappings = st.one_of(plausible, st.dictionaries(keys, values, max_size=5),
                     st.builds(lambda a, b: {**a, **b}, plausible,
                               st.dictionaries(keys, values, max_size=3)))
flag_values = st.one_of(st.sampled_from(["0.5", "[0.7,0.1]", "[1", "true", "no", "0012", "1e309",
                                         "classic", "[classic, spatial]", "", "\"x\"", "=",
                                         "-1", "nan"]), st.text(max_size=8))
sets = st.lists(st.builds(lambda k, v: f"{k}={v}", keys, flag_values), max_size=3)
seeds = st.one_of(st.none(), st.sampled_from(["3", "0:2", "[1,1]", "[0]", "x", "-1", "5:2",
                                              "[1,", "99999999999999999999"]))


@settings(max_examples=200, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
@given(mapping=mappings, set_flags=sets, seed_flag=seeds)
def test_random_configs_and_flags_end_in_0_or_one_line_and_2(tmp_path, capsys, mapping,
                                                             set_flags, seed_flag):
    work = tmp_path / "fuzz"
    work.mkdir(exist_ok=True)
    for old in work.iterdir():
        old.unlink()
    path = work / "fz.yaml"
    try:
        path.write_text(yaml.safe_dump(mapping, allow_unicode=True))
    except yaml.YAMLError:
        return
    flags = [f for s in set_flags for f in ("--set", s)]
    if seed_flag is not None:
        flags += ["--seeds", seed_flag]
    db = work / "fz.duckdb"
    for argv in (["config", str(path), *flags],
                 ["run", str(path), "--db", str(db), "--dry-run", *flags]):
        code = cli.main(argv)
        captured = capsys.readouterr()
        assert code in (0, 2), (argv, captured.err)
        if code == 2:
            lines = captured.err.strip().splitlines()
            assert len(lines) == 1 and lines[0].startswith("abm: error: "), captured.err
        else:
            assert captured.err == ""
        assert {p.name for p in work.iterdir()} == {"fz.yaml"}  # nothing written, ever


def test_the_dry_run_says_what_a_run_would_do_and_writes_nothing(tmp_path, capsys, small_db):
    before = digest(small_db)
    assert cli.main(["run", "nss_end", "--seeds", "0:3", "--set", "t_max=300", "--db",
                     str(small_db), "--dry-run"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[0] == f"dry run: 4 runs to simulate, 2 already in the database -> {small_db}"
    assert out[1].startswith("estimate: at most 1200 simulated seconds (4 runs")
    assert digest(small_db) == before
    assert not Path(str(small_db) + ".lock").exists()


def test_defaults_cover_every_key():
    assert set(DEFAULTS) == set(CONFIG_KEYS)
