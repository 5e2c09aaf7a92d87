"""REPORT.md and docs/results.md from a small database of every experiment kind: the
sections, the claims, and numbers that equal independent computations from the raw tables."""

from __future__ import annotations

import re

import numpy as np
import pandas as pd
import pytest
from scipy import stats as sps

from abm import cli
from abm.store import Store, read_sql_file
from analysis import claims as cl
from analysis import report

CELL = re.compile(r"^(-?[\d.]+)(?: %)? \[(-?[\d.]+|inf|\?), (-?[\d.]+|inf|\?)\]")


def table_after(text: str, caption: str) -> pd.DataFrame:
    """The markdown table that follows the first line starting with ``caption``."""
    lines = text.splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith(caption))
    rows = []
    for line in lines[start + 1:]:
        if line.startswith("|"):
            rows.append([c.strip() for c in line.strip("|").split("|")])
        elif rows:
            break
    return pd.DataFrame(rows[2:], columns=rows[0])


def cell(text: str) -> tuple[float, float, float]:
    m = CELL.match(text)
    assert m, text
    return tuple(float("nan") if g == "?" else float(g) for g in m.groups())


def clopper_pearson(x: float, n: float) -> tuple[float, float]:
    lo = 0.0 if x == 0 else sps.beta.ppf(0.025, x, n - x + 1)
    hi = 1.0 if x == n else sps.beta.ppf(0.975, x + 1, n - x)
    return 100 * lo, 100 * hi


def km_median(times: np.ndarray, done: np.ndarray) -> float:
    """The Kaplan-Meier median in a few lines: the first event time with S(t) <= 1/2."""
    order = np.lexsort((~done, times))
    t, e = times[order], done[order]
    at_risk, s = len(t), 1.0
    for ti, ei in zip(t, e, strict=True):
        if ei:
            s *= 1 - 1 / at_risk
            if s <= 0.5 + 1e-12:
                return float(ti)
        at_risk -= 1
    return float("inf")


@pytest.fixture(scope="module")
def written(small_paper_db, tmp_path_factory):
    out = tmp_path_factory.mktemp("report")
    with Store(small_paper_db, read_only=True) as store:
        path = report.write_report(store, out, out / "figures", "header line")
        results = report.write_results(store, out / "docs" / "results.md")
    return path.read_text(), results.read_text()


@pytest.fixture(scope="module")
def raw(small_paper_db):
    with Store(small_paper_db, read_only=True) as store:
        return {name: store.query(f"SELECT * FROM {name}") for name in
                ("runs", "snapshots", "games", "commitment_events", "first_words")}


def test_report_sections_and_one_line_per_claim(written):
    text, _ = written
    for section in report.SECTIONS:
        assert f"## {section.title}" in text
    lines = [line for line in text.splitlines() if re.match(r"- \*\*C\d+\*\*: ", line)]
    ids = [re.match(r"- \*\*(C\d+)\*\*", line).group(1) for line in lines]
    assert sorted(ids, key=lambda i: int(i[1:])) == [f"C{i}" for i in range(1, 39)]
    verdicts = [re.search(r"— \*\*([a-z ]+)\*\*$", line).group(1) for line in lines]
    assert set(verdicts) <= set(cl.VERDICTS)
    counts = {v: verdicts.count(v) for v in cl.VERDICTS}
    summary = re.search(r"Of 38 claims: (\d+) hold, (\d+) do not hold, (\d+) are inconclusive"
                        r" at this sample size, (\d+) are not measured", text)
    assert summary and [int(g) for g in summary.groups()] == [
        counts[cl.HOLDS], counts[cl.FAILS], counts[cl.INCONCLUSIVE], counts[cl.NOT_MEASURED]]
    # runs of 4000 s cannot tell about 12000 s, nor 5000 s about 40000 s
    assert "C15**: every naming-game run converges by 12000 s — measured not measured" in text
    assert re.search(r"- \*\*C30\*\*.*\*\*not measured\*\*", text)


def test_foraging_numbers_equal_the_snapshots(written, raw):
    text, _ = written
    table = table_after(text, "With 95 % intervals")
    runs, snaps = raw["runs"], raw["snapshots"]
    forage = runs[(runs.game_kind == "none") & (runs.locked == "none")]
    at = snaps[snaps.run_id.isin(forage.run_id) & (snaps.t == 12000.0)].merge(
        forage[["run_id", "p_sigma", "n_robots"]], on="run_id")
    for p_sigma, name in ((0.7, "strong"), (0.1, "weak")):
        g = at[np.isclose(at.p_sigma, p_sigma)]
        x = float((np.maximum(g.n_a, g.n_b) == g.n_robots).sum())
        row = table[(table.condition == name) & (table.t == "12000")].iloc[0]
        est, lo, hi = cell(row.consensus)
        assert est == pytest.approx(100 * x / len(g), abs=0.5)
        assert (lo, hi) == pytest.approx(clopper_pearson(x, len(g)), abs=0.5)
        assert cell(row.P_U)[0] == pytest.approx(g.n_u.mean(), abs=0.05)


def test_class_shares_and_kaplan_meier_medians_equal_the_runs(written, raw):
    text, _ = written
    table = table_after(text, "Shares of the classified runs")
    runs = raw["runs"]
    naming = runs[runs.game_kind == "naming"]
    assert len(table) == 4
    for _, row in table.iterrows():
        p_sigma = 0.7 if row.condition == "strong" else 0.1
        g = naming[(naming.game == row.game) & np.isclose(naming.p_sigma, p_sigma)]
        c = g[g.converged & g.w_e.notna()]
        assert int(row.classified) == len(c)
        for k in ("OO", "OX", "XO", "XX"):
            x = c[f"w_{k.lower()}"].sum()
            est, lo, hi = cell(row[f"{k} %"])
            assert est == pytest.approx(100 * x / len(c), abs=0.5)
            assert (lo, hi) == pytest.approx(clopper_pearson(x, len(c)), abs=0.5)
        times = np.where(g.converged, g.t_conv, g.t_end).astype(float)
        median = km_median(times, g.converged.to_numpy(dtype=bool))
        text_cell = row["median t_conv (Kaplan-Meier)"]
        assert f"{(~g.converged).sum()} of {len(g)} censored" in text_cell
        if np.isinf(median):
            assert text_cell.startswith(">")
        else:
            assert cell(text_cell.replace(" s [", " [", 1))[0] == pytest.approx(median, abs=0.5)


def test_exchange_rates_equal_the_games(written, raw):
    text, _ = written
    table = table_after(text, "Rates over 1000 to 2000 s")
    runs, games = raw["runs"], raw["games"]
    naming = runs[runs.game_kind == "naming"]
    assert len(table)
    for _, row in table.iterrows():
        p_sigma = 0.7 if row.condition == "strong" else 0.1
        g = naming[(naming.game == row.game) & np.isclose(naming.p_sigma, p_sigma)
                   & np.isclose(naming.p_s, float(row.p_s))]
        seconds = np.clip(np.minimum(g.t_end, 2000.0) - 1000.0, 0, None).sum()
        played = games[games.run_id.isin(g.run_id) & (games.t >= 1000) & (games.t < 2000)
                       & (games.speaker_state != "U") & (games.hearer_state != "U")]
        within = (played.speaker_state == played.hearer_state).sum() / seconds
        assert cell(row.within)[0] == pytest.approx(within, abs=6e-5)


def test_category_outcomes_equal_the_runs(written, raw):
    text, _ = written
    table = table_after(text, "Per r0 and P_s")
    runs = raw["runs"]
    cat = runs[runs.game_kind == "category"]
    for _, row in table.iterrows():
        g = cat[np.isclose(cat.r0, float(row.r0)) & np.isclose(cat.p_s, float(row.p_s))]
        x = g.t_word_conv.notna().sum()
        est, lo, hi = cell(row["word conv."])
        assert int(row.runs) == len(g) and est == pytest.approx(100 * x / len(g), abs=0.5)
        assert (lo, hi) == pytest.approx(clopper_pearson(x, len(g)), abs=0.5)
        assert cell(row["position error (m)"])[0] == pytest.approx(
            g.final_position_error.mean(), abs=5e-4)
        done = g.t_word_conv.notna().to_numpy()
        median = km_median(np.where(done, g.t_word_conv, g.t_end).astype(float), done)
        text_cell = row["median t_word (Kaplan-Meier)"]
        assert f"{(~done).sum()} of {len(g)} censored" in text_cell
        assert text_cell.startswith(">") if np.isinf(median) else (
            cell(text_cell.replace(" s [", " [", 1))[0] == pytest.approx(median, abs=0.5))


def test_results_file_holds_every_section_and_the_claims_table(written, small_paper_db):
    _, results = written
    for title in ("Foraging calibration", "Naming games: classes", "first-word origins",
                  "neighbourhoods", "communication and movement rates",
                  "Category game: outcomes", "Claims (docs/model.md §13)"):
        assert title in results
    claims = table_after(results, "## Claims")
    assert list(claims.id) == [f"C{i}" for i in range(1, 39)]
    assert set(claims.verdict) <= set(cl.VERDICTS)
    calib = table_after(results, "`sql/nss_calibration.sql`")
    with Store(small_paper_db, read_only=True) as store:
        q = store.query(read_sql_file("nss_calibration.sql"), {"times": [2000, 6000, 12000]})
    assert len(calib) == len(q)
    assert [float(v) for v in calib.p_o] == pytest.approx(list(q.p_o))
    assert [int(v) for v in calib.consensus] == list(q.consensus)


def test_pages_sharing_their_claim_data_equal_the_pages_alone(written, small_paper_db,
                                                              tmp_path):
    """abm paper reads the claims once for REPORT.md and docs/results.md: the same pages,
    and shared data never stands for a subset of the runs."""
    with Store(small_paper_db, read_only=True) as store:
        data = cl.ClaimData(store)
        path = report.write_report(store, tmp_path, tmp_path / "figures", "header line",
                                   data=data)
        results = report.write_results(store, tmp_path / "docs" / "results.md", data=data)
        assert (path.read_text(), results.read_text()) == written
        assert "claims" in vars(data)  # (evaluated once, on the data)
        with pytest.raises(ValueError, match="all the runs"):
            report.write_results(store, tmp_path / "r.md", runs_filter_sql="seed < 2",
                                 data=data)


def test_results_command_line(small_paper_db, tmp_path, capsys):
    out = tmp_path / "results.md"
    assert report.main([str(small_paper_db), "--results", str(out)]) == 0
    assert out.read_text().startswith("# Results")
    assert str(out) in capsys.readouterr().out


def test_summary_gives_intervals_and_censored_runs(small_paper_db, capsys, raw):
    assert cli.main(["summary", str(small_paper_db)]) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    assert lines[0].split()[:4] == ["experiment", "game", "p_sigma", "p_s"]
    runs = raw["runs"]
    conditions = runs.groupby(["experiment", "game", "p_sigma", "p_s"], dropna=False).ngroups
    assert len(lines) == 1 + conditions - 0  # one line per condition
    spatial = [line for line in lines if line.split()[:2] == ["s_naming", "spatial"]]
    assert len(spatial) == 4
    assert all(re.search(r"\d+ \[\d+-(\d+|inf)\] \(\d+ cens\.\)", line)
               or re.search(r"> \d+ \(\d+ cens\.\)", line) for line in spatial)
    for line in spatial:  # the censored count is the runs that did not converge
        p_sigma, p_s = float(line.split()[2]), float(line.split()[3])
        g = runs[(runs.game == "spatial") & np.isclose(runs.p_sigma, p_sigma)
                 & np.isclose(runs.p_s, p_s)]
        assert f"({(~g.converged).sum()} cens.)" in line
    assert all(re.search(r"OO \d+ \[\d+-\d+\], OX", line) for line in spatial)


def test_results_link_the_other_studies_that_exist(small_paper_db, tmp_path):
    docs = tmp_path / "docs"
    docs.mkdir()
    (docs / "results_scale.md").write_text("# scale\n")
    with Store(small_paper_db, read_only=True) as store:
        text = report.write_results(store, docs / "results.md").read_text()
    links = [line for line in text.splitlines() if line.startswith("- [")]
    assert len(links) == 1 and links[0].startswith("- [results_scale.md](results_scale.md)")
    assert "(`make scale-study`)" in links[0]
    (docs / "results_scale.md").unlink()
    with Store(small_paper_db, read_only=True) as store:
        text = report.write_results(store, docs / "results.md").read_text()
    assert "## The other studies" not in text


def test_results_carry_the_scale_study_in_short_under_the_default_profile(small_paper_db,
                                                                          tmp_path):
    docs = tmp_path / "docs"
    docs.mkdir()
    (docs / "results_scale.md").write_text("# scale\n\n## In short\n\n- **Scaled arena**: "
                                           "N^-0.25 [-0.27, -0.24].\n\n## The scaled arena\n")
    (docs / "results_scale.png").write_bytes(b"png")
    with Store(small_paper_db, read_only=True) as store:
        text = report.write_results(store, docs / "results.md").read_text()
        fit = report.write_results(store, docs / "results_fit.md", profile="fit").read_text()
    section = text.split("## At scale\n", 1)[1].split("\n## ", 1)[0]
    assert "- **Scaled arena**: N^-0.25 [-0.27, -0.24]." in section
    assert "![the naming games at scale, results_scale](results_scale.png)" in section
    assert "## The scaled arena" not in text  # the short reading only
    assert text.index("## At scale") < text.index("## The other studies")
    assert "not repeated here (but for the scale study's short reading above)." in text
    assert "## At scale" not in fit  # the scale study ran the default model


def test_results_name_their_profile(small_paper_db, tmp_path):
    with Store(small_paper_db, read_only=True) as store:
        fit = report.write_results(store, tmp_path / "results_fit.md", profile="fit")
        plain = report.write_results(store, tmp_path / "results.md")
    head = fit.read_text().splitlines()
    assert head[0] == "# Results (profile `fit`)"
    assert "--results results_fit.md" in head[2] and "with profile `fit`" in head[2]
    assert plain.read_text().splitlines()[0] == "# Results"
    assert "profile" not in plain.read_text().splitlines()[2]
