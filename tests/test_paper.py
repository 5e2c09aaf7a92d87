"""``abm paper`` end to end (analysis/paper.py) on a tiny stand-in for the paper's
experiments: one resumable sweep, every figure it can draw, REPORT.md and the results."""

from __future__ import annotations

import re

import pytest

from abm.config import build_experiment
from analysis import paper


@pytest.fixture
def tiny(monkeypatch):
    experiments = [
        build_experiment({"experiment": "nss_tiny", "t_max": 1500.0,
                          "grid": {"p_sigma": [0.7, 0.1]}}, "nss_tiny", seeds=3),
        build_experiment({"experiment": "spatial_tiny", "game": "spatial", "p_s": 0.002,
                          "t_max": 3000.0, "grid": {"p_sigma": [0.7, 0.1]}},
                         "spatial_tiny", seeds=3),
    ]
    monkeypatch.setattr(paper, "paper_experiments", lambda quick=False, profile=None: experiments)
    return experiments


def test_run_paper_sweeps_draws_reports_and_resumes(tiny, tmp_path, capsys):
    out = tmp_path / "paper"
    results = tmp_path / "results.md"
    report, path = paper.run_paper(out, workers=2, progress=False, results=results)
    assert (report.total, report.done, report.failed) == (12, 12, 0)
    assert path == out / "REPORT.md" and (out / "paper.duckdb").is_file()
    text = path.read_text()
    assert "12 runs in 2 experiment files" in text and "**Of 38 claims:" in text
    # the category game was not run: its claims say so instead of guessing
    assert "needs category-game runs — **not measured**" in text
    pngs = sorted(p.name for p in (out / "figures").glob("*.png"))
    assert "nss_end.png" in pngs and "cv.png" in pngs
    for png in pngs:  # every image the report shows was drawn
        assert (f"figures/{png}" in text) or png.startswith(("S", "disco", "xChange"))
    assert results.read_text().startswith("# Results")
    # where the time goes: per experiment, and per step of the command
    where = text.split("## Where the time goes", 1)[1]
    assert "| nss_tiny |" in where and "| spatial_tiny |" in where
    steps = re.search(r"Wall clock of each step: sweep (\d+) s; figures (\d+) s; "
                      r"REPORT.md (\d+) s; results.md (\d+) s", where)
    assert steps is not None and int(steps[1]) >= 1
    # a rerun simulates nothing and rewrites the report from the same runs
    again, _ = paper.run_paper(out, workers=1, progress=False)
    assert (again.done, again.skipped) == (0, 12)
    assert "not drawn" in capsys.readouterr().out  # figures lacking their runs say so
