"""The command line: run, query, summary, figures."""

from __future__ import annotations

import pytest

from abm import cli


@pytest.fixture(scope="module")
def small_db(tmp_path_factory):
    db = tmp_path_factory.mktemp("cli") / "demo.duckdb"
    code = cli.main(["run", "configs/paper/nss_end.yaml", "--db", str(db), "--quiet",
                     "--seeds", "3", "--set", "t_max=2000"])
    assert code == 0
    return db


def test_run_reports_what_it_wrote_and_a_rerun_skips_it(small_db, capsys):
    code = cli.main(["run", "configs/paper/nss_end.yaml", "--db", str(small_db), "--quiet",
                     "--seeds", "3", "--set", "t_max=2000"])
    assert code == 0
    assert "0 runs written, 6 already in the database" in capsys.readouterr().out


def test_query_inline_sql_as_table_and_csv(small_db, capsys):
    assert cli.main(["query", str(small_db), "-e", "SELECT count(*) AS n FROM runs"]) == 0
    out = capsys.readouterr().out
    assert out.split() == ["n", "6"]
    assert cli.main(["query", str(small_db), "--csv", "-e",
                     "SELECT p_sigma, count(*) AS n FROM runs GROUP BY 1 ORDER BY 1"]) == 0
    assert capsys.readouterr().out.splitlines() == ["p_sigma,n", "0.1,3", "0.7,3"]


def test_query_a_sql_file_with_parameters(small_db, capsys):
    assert cli.main(["query", str(small_db), "sql/nss_end.sql", "--csv",
                     "-p", "times=[1000, 2000]"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].startswith("run_id,experiment,seed,p_rho,p_sigma,t,pct_a")
    assert len(lines) == 1 + 6 * 2
    assert cli.main(["query", str(small_db), "nss_end.sql"]) == 2
    assert "needs parameter(s) times" in capsys.readouterr().err


def test_query_errors_exit_2(small_db, tmp_path, capsys):
    assert cli.main(["query", str(small_db), "-e", "SELECT nope FROM runs"]) == 2
    assert "query failed" in capsys.readouterr().err
    assert cli.main(["query", str(tmp_path / "none.duckdb"), "-e", "SELECT 1"]) == 2
    assert "no such database" in capsys.readouterr().err
    assert cli.main(["query", str(small_db), "missing.sql"]) == 2
    assert "no such SQL file" in capsys.readouterr().err


def test_summary_has_one_line_per_condition(small_db, capsys):
    assert cli.main(["summary", str(small_db)]) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    assert len(lines) == 3 and lines[0].split()[:4] == ["experiment", "game", "p_sigma", "p_s"]


def test_figures_nss_end_png_and_pdf(small_db, tmp_path, capsys):
    out = tmp_path / "figs"
    assert cli.main(["figures", str(small_db), "--only", "nss_end", "--out", str(out)]) == 0
    png = out / "nss_end.png"
    assert png.stat().st_size > 20_000 and (out / "nss_end.pdf").exists()
    assert str(png) in capsys.readouterr().out
    assert cli.main(["figures", str(small_db), "--only", "nope", "--out", str(out)]) == 2
    assert "unknown figure 'nope'" in capsys.readouterr().err


def test_config_prints_the_resolved_experiment(capsys):
    assert cli.main(["config", "configs/paper/nss_end.yaml"]) == 0
    out = capsys.readouterr().out
    assert "100 seeds x 2 conditions = 200 runs" in out and "p_sigma:\n  - 0.7\n  - 0.1" in out


def test_summary_neighbourhood_of_locked_runs(tmp_path, capsys):
    db = tmp_path / "locked.duckdb"
    assert cli.main(["run", "configs/paper/neigh.yaml", "--db", str(db), "--quiet",
                     "--seeds", "1", "--set", "t_max=1200", "--set", "locked_p=[3,22]"]) == 0
    capsys.readouterr()
    assert cli.main(["summary", str(db), "--neighbourhood", "--t-from", "600",
                     "--t-to", "1200"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].startswith("neighbourhoods over 600 to 1200 s")
    assert lines[1].split() == ["locked", "locked_p", "visit", "p_no_other", "mean_same",
                                "mean_all", "p_5_or_more", "p_5_or_more_same"]
    rows = [line.split() for line in lines[2:]]
    assert [r[1] for r in rows] == ["3", "22"]
    assert all(0.5 < float(r[3]) <= 1.0 and float(r[4]) <= float(r[5]) for r in rows)
    # the small population at |P_A| = 3 is the crowded one: more own-population neighbours
    assert float(rows[0][4]) > float(rows[1][4])
