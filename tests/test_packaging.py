"""The package stands on its own: a built wheel, installed outside the checkout, runs a
packaged experiment, a packaged query and a figure from an empty folder."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

from abm import cli
from abm.config import packaged_experiments, resolve_config

REPO = Path(__file__).resolve().parent.parent


def test_packaged_experiments_are_found_by_name(capsys):
    known = packaged_experiments()
    assert known["nss_end"] == ["paper/nss_end.yaml"]
    assert known["classic_weak_ps002"] == ["paper/naming/classic_weak_ps002.yaml"]
    assert "defaults" not in known
    assert cli.main(["config", "--list"]) == 0
    listed = capsys.readouterr().out.splitlines()
    assert len(listed) == sum(len(v) for v in known.values()) and any(
        line.split() == ["demo", "demo.yaml"] for line in listed)
    assert cli.main(["config", "demo"]) == 0
    assert capsys.readouterr().out.startswith("# experiment: demo (")
    assert cli.main(["config", "nss_endd"]) == 2
    assert "close names: nss_end" in capsys.readouterr().err
    assert cli.main(["config", "nss_end.yaml"]) == 0  # NAME.yaml works too
    capsys.readouterr()
    assert cli.main(["config", "paper/naming/classic_weak_ps002.yaml"]) == 0  # and its path
    assert "# experiment: classic_weak_ps002" in capsys.readouterr().out
    assert cli.main(["config", "paper/../../pyproject.toml"]) == 2
    capsys.readouterr()


def test_an_existing_path_wins_and_ambiguous_names_list_their_candidates(tmp_path, capsys,
                                                                          monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "nss_end").write_text("experiment: mine\nt_max: 300\n")
    assert resolve_config("nss_end") == Path("nss_end")
    import abm.config as config_mod

    monkeypatch.setattr(config_mod, "packaged_experiments",
                        lambda: {"twice": ["a/twice.yaml", "b/twice.yaml"]})
    assert cli.main(["config", "twice"]) == 2
    assert "ambiguous experiment name, packaged as a/twice.yaml, b/twice.yaml" in \
        capsys.readouterr().err


@pytest.mark.skipif(shutil.which("git") is None, reason="needs git to list the sources")
def test_a_wheel_installed_outside_the_checkout_works_from_an_empty_folder(tmp_path):
    # build from a copy of the tracked sources (a build must not litter the checkout)
    src = tmp_path / "src"
    files = subprocess.run(["git", "ls-files", "-co", "--exclude-standard"], cwd=REPO,
                           capture_output=True, text=True, check=True).stdout.split()
    for name in files:
        if name.split("/")[0] in ("abm", "analysis", "configs", "sql") or name in (
                "pyproject.toml", "README.md"):
            (src / name).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(REPO / name, src / name)
    wheels = tmp_path / "wheels"
    subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--quiet", "-w",
                    str(wheels), str(src)], check=True, capture_output=True, timeout=300)
    (wheel,) = wheels.glob("foraging_swarm_naming-*.whl")
    names = set(zipfile.ZipFile(wheel).namelist())
    for needed in ("abm/configs/defaults.yaml", "abm/configs/paper/nss_end.yaml",
                   "abm/configs/paper/naming/classic_weak_ps002.yaml",
                   "abm/configs/variants/naming_depth.yaml", "abm/sql/schema.sql",
                   "abm/sql/summary.sql", "analysis/notebooks/interaction_network.ipynb"):
        assert needed in names, needed
    target = tmp_path / "site"
    subprocess.run([sys.executable, "-m", "pip", "install", "--no-deps", "--quiet", "--target",
                    str(target), str(wheel)], check=True, capture_output=True, timeout=300)
    empty = tmp_path / "empty"
    empty.mkdir()
    env = {**{k: v for k, v in os.environ.items() if not k.startswith("ABM_")},
           "PYTHONPATH": str(target)}

    def abm(*args: str) -> subprocess.CompletedProcess:
        return subprocess.run([sys.executable, "-m", "abm.cli", *args], cwd=empty, env=env,
                              capture_output=True, text=True, timeout=300)

    where = subprocess.run(
        [sys.executable, "-c", "import abm, abm.configs, abm.sql, analysis, abm.store as s; "
         "print(abm.__file__, abm.configs.__file__, s.sql_files(), analysis.__file__, "
         "abm.CODE_VERSION)"], cwd=empty, env=env, capture_output=True, text=True, check=True)
    *paths, code_version = where.stdout.split()
    assert all(p.startswith(str(target)) for p in paths), paths  # not the checkout
    import abm as checkout

    assert code_version == checkout.CODE_VERSION  # the same engine, by its fingerprint
    run = abm("run", "nss_end", "--seeds", "1", "--set", "t_max=1200", "--db", "x.duckdb",
              "--quiet")
    assert run.returncode == 0, run.stderr
    assert "2 runs written" in run.stdout
    query = abm("query", "x.duckdb", "nss_end.sql", "-p", "times=[600, 1200]", "--csv")
    assert query.returncode == 0, query.stderr
    assert len(query.stdout.splitlines()) == 1 + 2 * 2
    figures = abm("figures", "x.duckdb", "--only", "nss_end", "--out", "figs")
    assert figures.returncode == 0, figures.stderr
    assert (empty / "figs" / "nss_end.png").stat().st_size > 10_000
    assert sorted(p.name for p in empty.iterdir()) == ["figs", "x.duckdb"]
