"""Nest messages (abm/interactions.py, docs/model.md §4.7): every read is logged, and the
logged reads are exactly what changed the commitments, at the paper's probabilities."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import stats

from abm.config import build_experiment, default_config
from abm.simulation import run
from abm.store import Store, read_sql_file
from abm.sweep import sweep
from analysis.trajectories import positions_of
from tests.conftest import recorded_run

CFG = default_config()


@pytest.mark.parametrize("scheme", ["per_visit", "per_step"])
def test_commitment_changes_by_message_are_exactly_the_reads_with_a_changing_outcome(scheme):
    rec = recorded_run(11, interaction=scheme, t_max=2500.0)
    ev, msg = rec["commitment_events"], rec["messages"]
    social = ev[ev.cause.isin(["recruitment", "cross_inhibition"])]
    changed = msg[msg.outcome != "nothing"]
    assert len(social) > 20 and len(msg) > 3 * len(changed)
    a = social.assign(outcome=social.cause.map({"recruitment": "recruited",
                                                "cross_inhibition": "inhibited"}),
                      sender=social.partner.astype(int))
    key = ["t", "robot", "sender", "outcome"]
    left = a[key].sort_values(key).to_numpy().tolist()
    right = changed.rename(columns={"reader": "robot"})[key].sort_values(key).to_numpy().tolist()
    assert left == right
    # the state a message carries and the reader's are those the commitment log implies
    recruited = changed[changed.outcome == "recruited"]
    assert (recruited.reader_state == "U").all() and (recruited.sender_state != "U").all()
    inhibited = changed[changed.outcome == "inhibited"]
    assert (inhibited.reader_state != inhibited.sender_state).all()
    assert (inhibited.sender_state != "U").all() and (inhibited.reader_state != "U").all()


def test_every_message_is_read_between_two_robots_in_the_nest_within_range():
    rec = recorded_run(12, t_max=2500.0)
    seg, msg = rec["segments"], rec["messages"]
    assert len(msg) > 50
    assert msg.reader_in_nest.all() and msg.sender_in_nest.all()
    assert (msg.t >= CFG.t_warmup).all()
    for row in msg.sample(40, random_state=0).itertuples():
        xr, yr = positions_of(seg, row.reader, [row.t])
        xs, ys = positions_of(seg, row.sender, [row.t])
        assert np.hypot(xr[0], yr[0]) < CFG.area_radius
        assert np.hypot(xs[0], ys[0]) < CFG.area_radius
        assert np.hypot(xr[0] - xs[0], yr[0] - ys[0]) < CFG.d_comm


def test_no_message_is_read_with_locked_populations():
    result = run(CFG.replace(locked="committed", t_max=600.0), 0)
    assert result.tables["messages"].num_rows == 0


@pytest.fixture(scope="module")
def rates(tmp_path_factory):
    db = tmp_path_factory.mktemp("rates") / "m.duckdb"
    exp = build_experiment({"experiment": "m", "t_max": 4000.0, "p_rho": 0.5,
                            "grid": {"p_sigma": [0.7, 0.1]}}, "m", seeds=6)
    sweep(exp.run_specs(), db, workers=2, progress=False)
    with Store(db, read_only=True) as store:
        return store.query(read_sql_file("message_rates.sql")).set_index("p_sigma")


def test_message_rates_estimate_the_recruitment_and_cross_inhibition_probabilities(rates):
    for p_sigma, row in rates.iterrows():
        assert row.runs == 6 and row.reads > 500
        # a binomial test of the logged outcomes against the configured probabilities
        assert stats.binomtest(int(row.recruited), int(row.recruit_chances), 0.5).pvalue > 1e-3
        assert stats.binomtest(int(row.inhibited), int(row.inhibit_chances),
                               p_sigma).pvalue > 1e-3
        # the 95 % Wilson intervals of the query bracket their estimates, and are narrow
        # enough that a wrong probability (0.5 for 0.7, say) would be caught
        assert row.p_recruited_lo < row.p_recruited < row.p_recruited_hi
        assert row.p_inhibited_lo < row.p_inhibited < row.p_inhibited_hi
        assert row.p_recruited_hi - row.p_recruited_lo < 0.12
        assert row.p_inhibited_hi - row.p_inhibited_lo < 0.15


@pytest.mark.parametrize("scheme", ["per_visit", "per_step"])
def test_sender_anywhere_lets_a_reader_in_the_nest_read_robots_outside_it(scheme):
    """Option sender_anywhere (docs/model.md §12): the reader is in the nest, the sender
    anywhere within d_comm; by default both are inside."""
    rec = recorded_run(15, interaction=scheme, t_max=1500.0, sender_anywhere=True)
    seg, msg = rec["segments"], rec["messages"]
    outside = msg[~msg.sender_in_nest]
    assert msg.reader_in_nest.all() and len(outside) > 5
    for row in outside.head(20).itertuples():
        xr, yr = positions_of(seg, row.reader, [row.t])
        xs, ys = positions_of(seg, row.sender, [row.t])
        assert np.hypot(xr[0], yr[0]) < CFG.area_radius <= np.hypot(xs[0], ys[0])
        assert np.hypot(xr[0] - xs[0], yr[0] - ys[0]) < CFG.d_comm
    default = recorded_run(15, interaction=scheme, t_max=1500.0)["messages"]
    assert default.sender_in_nest.all()
