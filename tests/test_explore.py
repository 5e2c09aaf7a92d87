"""abm explore: designs, resume, the tidy table's intervals, claims per point, the
mean-field model, and profiles (their order and their errors)."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest
import yaml

from abm import cli
from abm.config import ConfigError, load_experiment
from abm.store import Store
from analysis import explore, meanfield

TINY = {
    "study": "tiny",
    "design": "factorial",
    "seeds": 2,
    "set": {"t_max": 700.0, "t_warmup": 100.0},
    "factors": {"p_read": [0.3, 1.0], "second_letter_at": ["t2", "t_conv"]},
    "bases": [
        {"sp_strong": {"game": "spatial", "p_sigma": 0.7, "p_s": 0.01}},
        {"sp_weak": {"game": "spatial", "p_sigma": 0.1, "p_s": 0.01}},
        {"fo": {"game": "none", "grid": {"p_sigma": [0.7, 0.1]}}},
    ],
}


@pytest.fixture(scope="module")
def tiny_db(tmp_path_factory):
    folder = tmp_path_factory.mktemp("explore")
    spec = folder / "tiny.yaml"
    spec.write_text(yaml.safe_dump(TINY, sort_keys=False))
    db = folder / "tiny.duckdb"
    assert cli.main(["explore", str(spec), "--db", str(db), "--out", str(folder / "out"),
                     "--workers", "1", "--quiet"]) == 0
    return spec, db, folder


# ---------------------------------------------------------------------- designs
def test_factorial_design_has_every_cell_and_the_extra_points():
    study = explore.parse_study({
        "design": "factorial", "seeds": 1, "bases": [{"b": {}}],
        "factors": {"p_read": [0.3, 0.6, 1.0], "visit": ["uniform", "depth"],
                    "p_return": {"range": [0.001, 0.01], "log": True, "levels": 3}},
        "extra_points": [{}]})
    pts = explore.points(study)
    assert len(pts) == 3 * 2 * 3 + 1
    assert {p.values["p_return"] for p in pts[:-1]} == {0.001, 0.00316228, 0.01}
    assert pts[-1].extra and pts[-1].values == {"p_read": 0.3, "visit": "uniform",
                                                "p_return": 0.002}
    combos = {tuple(p.values.values()) for p in pts[:-1]}
    assert len(combos) == 18


def test_morris_and_sobol_designs_have_salib_shapes():
    from SALib.sample import morris, sobol

    factors = {"p_read": {"range": [0.1, 1.0]}, "crw_alpha": {"range": [1.1, 2.0]},
               "uncommitted_play": ["speak_hear", "hear", "none"]}
    m = explore.parse_study({"design": "morris", "trajectories": 3, "levels": 4,
                             "sample_seed": 5, "bases": [{"b": {}}], "factors": factors})
    X = explore.design_matrix(m)
    assert X.shape == (3 * (3 + 1), 3)
    problem = explore.salib_problem(m)
    assert np.array_equal(X, morris.sample(problem, 3, num_levels=4, seed=5))
    assert len(explore.points(m)) == 12
    s = explore.parse_study({"design": "sobol", "samples": 8, "bases": [{"b": {}}],
                             "factors": factors})
    Y = explore.design_matrix(s)
    assert Y.shape == (8 * (3 + 2), 3)
    assert np.array_equal(Y, sobol.sample(problem, 8, calc_second_order=False, seed=1))
    values = [p.values["uncommitted_play"] for p in explore.points(s)]
    assert set(values) <= {"speak_hear", "hear", "none"}


def test_bad_specs_are_one_line_errors(tmp_path, capsys):
    with pytest.raises(ConfigError, match="factors.p_reed: unknown key"):
        explore.parse_study({"bases": [{"b": {}}], "factors": {"p_reed": [0.1, 0.2]}})
    with pytest.raises(ConfigError, match="design: expected one of"):
        explore.parse_study({"design": "lhs", "bases": [{"b": {}}],
                             "factors": {"p_read": [0.1, 0.2]}})
    spec = tmp_path / "bad.yaml"
    spec.write_text("study: bad\nfactors: {p_read: [0.1, 2.0]}\nbases: [{b: {}}]\n")
    assert cli.main(["explore", str(spec), "--db", str(tmp_path / "x.duckdb")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "p_read" in err


def test_analysis_keys_and_ignored_keys_share_runs():
    study = explore.parse_study(TINY, "tiny")
    pts, runs_map, specs = explore.study_plan(study)
    assert len(pts) == 4
    # second_letter_at changes no run: 2 simulated points x (2 + 2 + 2 x 2) runs
    assert len(specs) == 2 * (2 + 2 + 4)
    by_point = runs_map.groupby("point").experiment.apply(tuple)
    assert by_point["tiny-000"] == by_point["tiny-001"]  # t2 and t_conv: the same runs
    assert by_point["tiny-000"] != by_point["tiny-002"]
    assert all(name.startswith("tiny__") and name.count("__") == 2
               for name in runs_map.experiment)


# ---------------------------------------------------------------------- the study
def test_a_second_explore_simulates_nothing(tiny_db, capsys):
    spec, db, folder = tiny_db
    assert cli.main(["explore", str(spec), "--db", str(db), "--out", str(folder / "out"),
                     "--workers", "1", "--quiet", "--no-analysis"]) == 0
    out = capsys.readouterr().out
    assert "explore tiny: 0 runs simulated, 16 already in the database" in out
    for name in ("tiny_observables.csv", "tiny_claims.csv", "tiny_sensitivity.csv",
                 "tiny.md", "figures/tiny_observables.png", "figures/tiny_sensitivity.png"):
        assert (folder / "out" / name).exists(), name


def _point_runs(store, study, point):
    return explore.plan_run_ids(store, explore.parse_study(study, "tiny"))[point]


def test_the_tidy_table_intervals_are_bootstrap_and_wilson_of_the_point_runs(tiny_db):
    _, db, _ = tiny_db
    with Store(db, read_only=True) as store:
        table = store.query("SELECT * FROM explore_observables WHERE point = 'tiny-001'")
        ids = _point_runs(store, TINY, "tiny-001")
        runs = store.query("SELECT * FROM runs WHERE run_id IN (SELECT unnest($ids))",
                           {"ids": ids})
    assert len(runs) == 8
    # class OX+XO under spatial strong, t_conv reading: a bootstrap of the per-run weights
    sp = runs[(runs.game == "spatial") & np.isclose(runs.p_sigma, 0.7)]
    sp = sp[sp.converged.fillna(False) & sp.w_e.notna()]
    w = (sp.w_ox_t_conv + sp.w_xo_t_conv).to_numpy(dtype=float)
    row = table[(table.observable == "complete_OX+XO") & (table.game == "spatial")
                & (table.condition == "strong")].iloc[0]
    if len(w):
        rng = np.random.default_rng(explore.BOOT_SEED)
        boot = w[rng.integers(0, len(w), size=(explore.BOOT_B, len(w)))].mean(axis=1)
        assert row.estimate == pytest.approx(w.mean())
        assert row.lo == pytest.approx(np.quantile(boot, 0.025))
        assert row.hi == pytest.approx(np.quantile(boot, 0.975))
        assert row.n == len(w)
    # converged share: Wilson's score interval
    g = runs[(runs.game == "spatial") & np.isclose(runs.p_sigma, 0.1)]
    x, n = float(g.converged.fillna(False).sum()), len(g)
    z = 1.959963984540054
    p = x / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    row = table[(table.observable == "converged") & (table.condition == "weak")].iloc[0]
    assert (row.estimate, row.lo, row.hi, row.n) == pytest.approx(
        (p, max(0.0, centre - half), min(1.0, centre + half), n))


def test_the_claims_of_a_point_use_only_its_runs(tiny_db, monkeypatch):
    _, db, _ = tiny_db
    import analysis.claims as claims_mod

    seen = []
    original = claims_mod.evaluate

    def spy(data, ids=None, alpha=claims_mod.ALPHA):
        seen.append(set(data.store.query("SELECT run_id FROM runs").run_id))
        return original(data, ids, alpha)

    monkeypatch.setattr(claims_mod, "evaluate", spy)
    study = explore.parse_study(TINY, "tiny")
    with Store(db, read_only=True) as store:
        ids = explore.plan_run_ids(store, study)
        stored = store.query("SELECT * FROM explore_claims WHERE point = 'tiny-002'")
        fresh = explore.point_claims(store, ids["tiny-002"])
        everything = set(store.query("SELECT run_id FROM runs").run_id)
    assert seen == [set(ids["tiny-002"])] and seen[0] < everything
    assert list(stored.verdict) == list(fresh.verdict)
    assert (stored.runs == len(ids["tiny-002"])).all()


def test_the_t_conv_reading_reads_the_t_conv_weights(tiny_db):
    _, db, _ = tiny_db
    study = explore.parse_study(TINY, "tiny")
    with Store(db, read_only=True) as store:
        ids = explore.plan_run_ids(store, study)["tiny-001"]
        with explore.reading_subset(store, ids, "t_conv"):
            inside = store.query("SELECT run_id, w_oo, second_letter_at, game_kind FROM runs")
        raw = store.query("SELECT run_id, w_oo_t_conv FROM runs")
    both = inside.merge(raw, on="run_id")
    assert len(both) == len(ids)
    assert (both.w_oo.fillna(-1) == both.w_oo_t_conv.fillna(-1)).all()
    assert (both.second_letter_at[both.game_kind == "naming"] == "t_conv").all()


# ---------------------------------------------------------------------- mean field
def test_without_recruitment_or_inhibition_the_uncommitted_decay_exponentially():
    r = meanfield.Rates(gamma=0.002, rho=0.0, sigma=0.0, n=50.0)
    t = np.array([0.0, 300.0, 1000.0, 4000.0])
    sol = meanfield.solve(r, 4000.0, t_eval=t)
    u = r.n - sol.y.sum(axis=0)
    assert np.allclose(u, 50.0 * np.exp(-0.002 * t), rtol=1e-6)
    assert np.allclose(sol.y[0], sol.y[1])
    # decision: A = B = N (1 - e^-gamma t) / 2 never reaches 96 % of N by one source
    assert meanfield.decision_time(r, asymmetry=0.0, t_end=1e5) == math.inf


def test_the_symmetric_state_and_the_instability_rate_have_their_closed_forms():
    for rho, sigma in ((1.0, 1.0), (0.3, 0.7), (2.0, 0.1)):
        r = meanfield.Rates(0.0, rho, sigma)
        assert meanfield.symmetric_uncommitted(r) == pytest.approx(sigma / (2 * rho + sigma))
    for x in (0.25, 1.0, 4.0):
        assert meanfield.ratio_for(x) == pytest.approx((14 * x + 1) / (2 * x + 1))
    assert meanfield.needed_recruit_over_sigma(5.0) == pytest.approx(1.0)


def test_exposures_integrate_the_piecewise_constant_counts():
    events = pd.DataFrame({"t": [10.0, 20.0, 30.0, 50.0],
                           "old_state": ["U", "U", "A", "U"],
                           "new_state": ["A", "B", "U", "A"],
                           "cause": ["discovery", "recruitment", "cross_inhibition",
                                     "recruitment"]})
    e = meanfield.exposures(events, 4, 0.0, 60.0)
    # U: 4 on [0,10), 3 on [10,20), 2 on [20,30), 3 on [30,50), 2 on [50,60)
    assert e["u_s"] == pytest.approx(40 + 30 + 20 + 60 + 20)
    # U (A + B) / N: 0, 3*1/4*10, 2*2/4*10, 3*1/4*20, 2*2/4*10
    assert e["ua_s"] == pytest.approx(7.5 + 10 + 15 + 10)
    # 2 A B / N: A = B = 1 on [20, 30), then A = 1, B = 1 on [50, 60) (A back, B still)
    assert e["ab_s"] == pytest.approx(2 * 1 * 1 / 4 * 10 + 2 * 1 * 1 / 4 * 10)
    assert (e["discoveries"], e["recruitments"], e["inhibitions"]) == (1, 2, 1)


# ---------------------------------------------------------------------- profiles
@pytest.fixture
def packaged_profile(tmp_path, monkeypatch):
    import abm.config as config_mod

    real = config_mod.config_files()
    (tmp_path / "profiles").mkdir()
    (tmp_path / "profiles" / "trial.yaml").write_text(
        "p_read: 0.5\np_return: 0.01\nt_max: 500\n")
    monkeypatch.setattr(config_mod, "config_files",
                        lambda: _Overlay(real, tmp_path))
    return tmp_path


class _Overlay:
    """configs/ with a profiles/ folder of the test's own."""

    def __init__(self, real, extra):
        self.real, self.extra = real, extra

    def __truediv__(self, name):
        return self.extra / name if name == "profiles" else self.real / name

    def iterdir(self):
        return self.real.iterdir()


def test_profile_order_defaults_profile_file_set(packaged_profile, tmp_path):
    exp_file = tmp_path / "exp.yaml"
    exp_file.write_text("experiment: trial_exp\np_return: 0.005\n")
    plain = load_experiment(exp_file)
    assert (plain.base.p_read, plain.base.p_return, plain.base.t_max) == (0.3, 0.005, 12000.0)
    exp = load_experiment(exp_file, [("t_max", 300)], profile="trial")
    assert exp.base.p_read == 0.5          # the profile over the defaults
    assert exp.base.p_return == 0.005      # the file over the profile
    assert exp.base.t_max == 300.0         # --set over everything
    assert exp.base.visit == "uniform"     # untouched keys keep their default
    assert exp.run_specs()[0].run_id != plain.run_specs()[0].run_id
    assert load_experiment(exp_file, profile="default").base == plain.base


def test_an_unknown_profile_is_one_line_and_exit_2(tmp_path, capsys):
    exp_file = tmp_path / "exp.yaml"
    exp_file.write_text("experiment: trial_exp\nt_max: 300\n")
    for command in (["run", str(exp_file), "--profile", "nope", "--db",
                     str(tmp_path / "x.duckdb")], ["config", str(exp_file), "--profile", "nope"],
                    ["paper", "--profile", "nope", "--out", str(tmp_path / "p")]):
        assert cli.main(command) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and "--profile nope: no such profile" in err, err
    assert not (tmp_path / "x.duckdb").exists() and not (tmp_path / "p").exists()
    assert cli.main(["config", str(exp_file), "--profile", "default"]) == 0


def test_the_report_shows_the_other_profile_side_by_side(tiny_db, tmp_path):
    import shutil

    from analysis.claims import evaluate_claims
    from analysis.paper import other_profiles
    from analysis.report import profiles_side_by_side

    _, db, _ = tiny_db
    (tmp_path / "paper").mkdir()
    shutil.copy(db, tmp_path / "paper" / "paper.duckdb")
    others = other_profiles(tmp_path / "paper-trial", "trial", quick=False)
    assert others == {"default": tmp_path / "paper" / "paper.duckdb"}
    assert other_profiles(tmp_path / "paper", None, quick=False) == {}
    with Store(db, read_only=True) as store:
        claims = evaluate_claims(store, "seed = 0").set_index("id", drop=False)
        both = evaluate_claims(store).set_index("id", drop=False)
    lines = profiles_side_by_side(claims, "trial", others)
    assert lines[0] == "## Profiles side by side"
    rows = [line for line in lines if line.startswith("| C")]
    assert len(rows) == len(claims)
    c26 = next(r for r in rows if r.startswith("| C26 |")).split(" | ")
    assert c26[1].startswith(f"**{claims.loc['C26', 'verdict']}**")
    assert c26[2].startswith(f"**{both.loc['C26', 'verdict']}**")


def test_the_paper_under_the_paper_fit_profile_changes_only_its_keys():
    import yaml as _yaml

    from abm.config import config_files, load_profile
    from analysis.paper import paper_experiments

    shipped = _yaml.safe_load((config_files() / "profiles" / "paper_fit.yaml").read_text())
    assert load_profile("paper_fit") == shipped
    literal = {e.name: e for e in paper_experiments(quick=True)}
    fitted = {e.name: e for e in paper_experiments(quick=True, profile="paper_fit")}
    assert literal.keys() == fitted.keys()
    for name, exp in fitted.items():
        changed = {k for k, v in exp.base.to_dict().items()
                   if v != literal[name].base.to_dict()[k]}
        assert changed <= set(shipped), (name, changed)


def test_a_study_page_of_its_own_keeps_its_title_and_leaves_out_the_profile(tiny_db, tmp_path):
    """``make avoidance`` writes a page of the fidelity page's form: its own title and make
    target, and no comparison with the paper_fit profile, which that study does not choose;
    docs/fidelity.md keeps both."""
    from analysis import fidelity

    spec, db, _ = tiny_db
    study = [explore.load_study(spec)]
    own = fidelity.write_fidelity(db, study, tmp_path / "own.md", tmp_path / "figs",
                                  title="A study of its own", made_by="make own",
                                  profile=None).read_text()
    assert own.startswith("# A study of its own\n\nGenerated by `make own` (")
    assert "## Study `tiny`" in own and "## Reading" in own
    assert "paper_fit" not in own and "profile" not in own.split("## Reading")[1]
    page = fidelity.write_fidelity(db, study, tmp_path / "f.md", tmp_path / "figs").read_text()
    assert page.startswith(f"# {fidelity.TITLE}\n\nGenerated by `make explore` (")
    reading = page.split("## Reading")[1]
    assert "no profile is suggested" in reading or "configs/profiles/paper_fit.yaml" in reading


def test_where_the_robots_are_is_read_from_the_snapshots_after_warm_up(tiny_db):
    from analysis import fidelity

    spec, db, _ = tiny_db
    study = explore.load_study(spec)
    with Store(db, read_only=True) as store:
        ids = explore.plan_run_ids(store, study)
        runs = fidelity.crowding_runs(store, ids)
        one = runs.run_id.iloc[0]
        snap = store.query("SELECT s.t, s.n_in_nest, s.n_in_sources, r.t_warmup, r.n_events, "
                           "r.t_end FROM snapshots s JOIN runs r USING (run_id) WHERE "
                           "run_id = ?", [one])
    assert len(runs) == sum(len(v) for v in ids.values())
    after = snap[snap.t > snap.t_warmup]
    row = runs[runs.run_id == one].iloc[0]  # (points that differ in analysis keys share runs)
    assert row.nest == pytest.approx(after.n_in_nest.mean())
    assert row.sources == pytest.approx(after.n_in_sources.mean())
    assert row.events_per_s == pytest.approx(snap.n_events.iloc[0] / snap.t_end.iloc[0])


def test_the_crowding_reading_follows_the_intervals():
    from analysis import fidelity

    rng = np.random.default_rng(5)

    def runs(point, nest, sources, n=12):
        return pd.DataFrame({"point": point, "game": "spatial", "condition": "strong",
                             "run_id": [f"{point}-{i}" for i in range(n)],
                             "nest": rng.normal(nest, 0.3, n),
                             "sources": rng.normal(sources, 0.2, n),
                             "events_per_s": rng.normal(1.5, 0.05, n)})

    crowded = pd.concat([runs("d", 6, 3), runs("c", 15, 0.5)])
    lines = fidelity.crowding_section(crowded, {"d"})
    text = "\n".join(lines)
    assert "| c | spatial | strong | 12 |" in text and "| d | spatial | strong | 12 |" in text
    assert "c against the literal defaults, over all its runs: robots in the nest x2." in text
    assert "the robots crowd at the nest" in text
    same = fidelity.crowding_section(pd.concat([runs("d", 6, 3), runs("s", 6, 3)]), {"d"})
    assert "not measurably different" in "\n".join(same)
    assert "*No run with occupancy snapshots.*" in fidelity.crowding_section(pd.DataFrame(),
                                                                             {"d"})


def test_points_of_equal_value_keep_their_order_by_name_whatever_the_last_bits():
    """The page names a typical point and the lowest one: points made of the same runs (an
    inert factor) differ only in the last bits of DuckDB's sums, and the page names the
    same point at every regeneration, by name; real differences still order."""
    from analysis.fidelity import by_value_then_point

    one = 1.19
    # the point named first holds the value one bit larger: by value alone it comes second
    values = pd.Series([np.nextafter(one, 2.0), one, 0.9, math.inf], index=[10, 11, 12, 13])
    points = pd.Series(["study-000", "study-001", "study-002", "study-003"], index=values.index)
    assert values[10] > values[11]
    assert by_value_then_point(values, points) == [12, 10, 11, 13]
    assert by_value_then_point(values[::-1], points[::-1]) == [12, 10, 11, 13]
    values[10] = one + 1e-9  # a real difference
    assert by_value_then_point(values, points) == [12, 11, 10, 13]
