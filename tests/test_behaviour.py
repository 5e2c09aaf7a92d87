"""Foraging rules (docs/model.md §3, §4) checked on recorded runs and instrumented simulations."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from abm import behaviour as bh
from abm.config import default_config
from abm.motion import NEST, SOURCE_A, SOURCE_B, T0, T1, Arena
from abm.simulation import Simulation
from analysis.trajectories import positions_of
from tests.conftest import recorded_run

CFG = default_config()
ARENA = Arena.from_config(CFG)


def pos(seg: pd.DataFrame, robot: int, t: float) -> np.ndarray:
    x, y = positions_of(seg, robot, [t])
    return np.array([x[0], y[0]])


@pytest.mark.parametrize("scheme", ["per_visit", "per_step"])
def test_recruitment_and_cross_inhibition_need_both_robots_in_the_nest_within_d_comm(scheme):
    rec = recorded_run(1, interaction=scheme, t_max=3000.0)
    seg, ev = rec["segments"], rec["commitment_events"]
    social = ev[ev.cause.isin(["recruitment", "cross_inhibition"])]
    assert len(social) > 20
    assert set(social.cause) == {"recruitment", "cross_inhibition"}
    for row in social.itertuples():
        reader, sender = pos(seg, row.robot, row.t), pos(seg, int(row.partner), row.t)
        assert np.hypot(*reader) < CFG.area_radius
        assert np.hypot(*sender) < CFG.area_radius
        assert np.hypot(*(reader - sender)) < CFG.d_comm
    assert (social.t >= CFG.t_warmup).all()


def test_commitment_changes_follow_the_rules_of_the_states():
    ev = recorded_run(1, t_max=3000.0)["commitment_events"]
    rec = ev[ev.cause == "recruitment"]
    assert (rec.old_state == "U").all() and rec.new_state.isin(["A", "B"]).all()
    cross = ev[ev.cause == "cross_inhibition"]
    assert cross.old_state.isin(["A", "B"]).all() and (cross.new_state == "U").all()
    assert not (ev.cause == "abandonment").any()  # P_alpha = 0
    # the recorded old state is always the state the previous event left
    for _, g in ev.groupby("robot"):
        g = g.sort_values("t")
        assert (g.old_state.iloc[1:].to_numpy() == g.new_state.iloc[:-1].to_numpy()).all()
        assert g.old_state.iloc[0] == "U"


def test_discovery_only_on_source_entry_after_warmup():
    rec = recorded_run(2, t_max=4000.0)
    seg, ev = rec["segments"], rec["commitment_events"]
    disc = ev[ev.cause == "discovery"]
    assert len(disc) > 5
    assert (disc.t > CFG.t_warmup).all() and (disc.old_state == "U").all()
    for row in disc.itertuples():
        source = SOURCE_A if row.new_state == "A" else SOURCE_B
        centre = ARENA.centres[source]
        at = np.hypot(*(pos(seg, row.robot, row.t) - centre))
        before = np.hypot(*(pos(seg, row.robot, row.t - 1e-3) - centre))
        after = np.hypot(*(pos(seg, row.robot, row.t + 0.5) - centre))
        assert at == pytest.approx(CFG.area_radius, abs=1e-9)
        assert before > CFG.area_radius > after


def test_no_commitment_and_no_homing_during_warmup():
    sim = Simulation(CFG.replace(t_max=400.0), seed=4)
    seen = []
    decide = sim.behaviour.decide

    def spy(r, kind, t, data):
        seen.append((kind, t))
        return decide(r, kind, t, data)

    sim.behaviour.decide = spy
    sim.run()
    perceiving = (bh.Decision.HOMING, bh.Decision.DISCOVERY)
    assert all(t > CFG.t_warmup for kind, t in seen if kind in perceiving)
    assert any(kind == bh.Decision.HOMING for kind, _ in seen)
    assert all(t >= CFG.t_warmup for t, *_ in sim.commitments.events)


def test_homing_starts_on_the_control_step_grid():
    sim = Simulation(CFG.replace(t_max=1500.0), seed=5)
    homing = []
    decide = sim.behaviour.decide

    def spy(r, kind, t, data):
        if kind == bh.Decision.HOMING:
            homing.append(t)
        return decide(r, kind, t, data)

    sim.behaviour.decide = spy
    sim.run()
    steps = np.array(homing) / CFG.tau_c
    assert len(steps) > 50
    assert np.abs(steps - np.round(steps)).max() < 1e-6


@pytest.mark.parametrize("scheme", ["per_visit", "per_step"])
def test_trajectories_tile_time_continuously_and_carry_the_commitment(scheme):
    rec = recorded_run(6, interaction=scheme, t_max=2500.0)
    seg, ev = rec["segments"], rec["commitment_events"]
    for robot, g in seg.groupby("robot"):
        g = g.sort_values("t0")
        assert g.t0.iloc[0] == 0.0 and g.t1.iloc[-1] == pytest.approx(2500.0)
        assert np.allclose(g.t0.to_numpy()[1:], g.t1.to_numpy()[:-1], atol=1e-9)
        assert np.allclose(g.x0.to_numpy()[1:], g.x1.to_numpy()[:-1], atol=1e-9)
        assert np.allclose(g.y0.to_numpy()[1:], g.y1.to_numpy()[:-1], atol=1e-9)
        dh = g.heading0.to_numpy()[1:] - g.heading1.to_numpy()[:-1]
        assert np.allclose(np.angle(np.exp(1j * dh)), 0.0, atol=1e-7)
        # the state column is the commitment implied by the events
        mine = ev[ev.robot == robot].sort_values("t")
        mid = 0.5 * (g.t0.to_numpy() + g.t1.to_numpy())
        k = np.searchsorted(mine.t.to_numpy(), mid, side="right")
        states = np.concatenate([["U"], mine.new_state.to_numpy()])[k]
        assert (states == g.state.to_numpy()).all()


def test_no_decision_ever_acts_on_a_stale_plan():
    """Per-step reading interrupts robots mid-plan: every decision that runs belongs to
    the plan installed at that moment and falls within its span."""
    sim = Simulation(CFG.replace(interaction="per_step", t_max=2500.0), seed=7)
    swarm = sim.swarm
    checked = {"decisions": 0, "interrupts": 0}
    decide = sim.behaviour.decide
    interrupt = sim.behaviour.replan

    def spy_decide(r, kind, t, data):
        plan = swarm.plans[r]
        assert plan[0, T0] <= t + 1e-9 <= plan[-1, T1] + 2e-9
        if kind == bh.Decision.NEST_ARRIVAL:
            assert t == pytest.approx(plan[-1, T1])
            assert math.hypot(*swarm.pose(r, t)[:2]) < CFG.area_radius
        checked["decisions"] += 1
        return decide(r, kind, t, data)

    def spy_interrupt(r, cause):
        checked["interrupts"] += 1
        return interrupt(r, cause)

    sim.behaviour.decide = spy_decide
    sim.behaviour.replan = spy_interrupt
    sim.run()
    assert checked["interrupts"] > 20 and checked["decisions"] > 200


def test_per_step_interactions_happen_on_the_step_grid():
    ev = recorded_run(1, interaction="per_step", t_max=3000.0)["commitment_events"]
    social = ev[ev.cause.isin(["recruitment", "cross_inhibition"])]
    steps = social.t.to_numpy() / CFG.tau_c
    assert np.abs(steps - np.round(steps)).max() < 1e-6


def test_depth_visits_stop_on_the_line_to_the_centre_within_the_edge():
    sim = Simulation(CFG.replace(visit="depth"), seed=0)
    for x, y in [(-2.0, 0.3), (1.5, -1.0), (0.0, 3.0)]:
        for area in (NEST, SOURCE_A, SOURCE_B):
            cx, cy = ARENA.centres[area]
            tx, ty = sim.behaviour.target_point(0, area, x, y)
            d_target = math.hypot(tx - cx, ty - cy)
            assert d_target <= CFG.area_radius + 1e-12
            cross = (tx - cx) * (y - cy) - (ty - cy) * (x - cx)
            assert abs(cross) < 1e-9  # collinear with the robot and the centre
            assert (tx - cx) * (x - cx) + (ty - cy) * (y - cy) >= 0  # on the robot's side


def test_uniform_visit_targets_fill_the_disc_uniformly():
    sim = Simulation(CFG, seed=0)
    pts = np.array([sim.behaviour.target_point(0, NEST, 1.0, 1.0) for _ in range(20000)])
    r = np.hypot(pts[:, 0], pts[:, 1]) / CFG.area_radius
    assert r.max() <= 1.0
    # uniform in the disc: P(r < q) = q^2
    for q in (0.3, 0.5, 0.8):
        assert np.mean(r < q) == pytest.approx(q * q, abs=0.015)


def test_locked_committed_populations_never_change_and_keep_their_loop():
    rec = recorded_run(0, locked="committed", locked_p=10, t_max=800.0)
    assert rec["commitment_events"].empty
    snap = rec["snapshots"]
    assert (snap.n_a == 10).all() and (snap.n_b == 40).all()
    seg = rec["segments"]
    late = seg[seg.t0 > 600.0]
    on_a = late[late.x0 < -1.0]
    assert set(on_a.state) == {"A"}  # only A robots go to A's side


def test_locked_exploring_swarm_never_commits():
    rec = recorded_run(0, locked="exploring", t_max=1500.0)
    assert rec["commitment_events"].empty
    assert (rec["snapshots"].n_u == 50).all()


def test_abandonment_follows_a_geometric_clock_from_each_commitment():
    """P_alpha > 0 (docs/model.md §4.8): a committed robot abandons after a geometric number
    of control steps counted from its commitment, becomes uncommitted and explores."""
    p_alpha = 0.0005
    result = recorded_run(13, p_alpha=p_alpha, t_max=6000.0, p_sigma=0.0)
    ev, seg = result["commitment_events"], result["segments"]
    ab = ev[ev.cause == "abandonment"]
    assert len(ab) > 30
    assert (ab.old_state != "U").all() and (ab.new_state == "U").all()
    steps = ab.t.to_numpy() / CFG.tau_c
    assert np.abs(steps - np.round(steps)).max() < 1e-6  # on the control-step grid
    # every commitment is followed by its abandonment or censored at t_max (with
    # P_sigma = 0 nothing else ends it): the censored maximum-likelihood estimate of the
    # per-step probability is events / steps at risk
    events, at_risk = 0, 0.0
    for _robot, g in ev.sort_values("t").groupby("robot"):
        rows = list(g.itertuples())
        for k, row in enumerate(rows):
            if row.new_state == "U":
                continue
            end = rows[k + 1] if k + 1 < len(rows) else None
            stop = end.t if end is not None else 6000.0
            at_risk += (stop - row.t) / CFG.tau_c
            events += end is not None
    assert events == len(ab)
    estimate = events / at_risk
    half_width = 3 * estimate / math.sqrt(events)  # three standard errors
    assert abs(estimate - p_alpha) < half_width < 0.5 * p_alpha  # and 2x or 0.5x is excluded
    # after abandoning, a robot explores: its segments are uncommitted random-walk steps
    r, t = int(ab.iloc[0].robot), float(ab.iloc[0].t)
    after = seg[(seg.robot == r) & (seg.t0 >= t) & (seg.t0 < t + 20)]
    assert (after.state == "U").all() and after.area.isna().any()


def test_committed_robots_pause_at_their_nest_points_for_a_geometric_time():
    """Option nest_dwell_s (docs/model.md §12.1): after each nest point, a pause of a
    geometric number of control steps with the given mean, spent inside the nest; the
    visit (and its read) ends when the pause does."""
    mean = 8.0
    rec = recorded_run(14, nest_dwell_s=mean, t_max=3000.0)
    seg, msg = rec["segments"], rec["messages"]
    pauses = seg[(seg.kind == "rotate") & (seg.heading0 == seg.heading1)
                 & (seg.t1 - seg.t0 > 1e-9) & (seg.state != "U")]
    # rotations of zero angle are pauses; split at nothing: whole pauses are single rows,
    # except the one cut at t_max
    pauses = pauses[pauses.t1 < 3000.0]
    assert len(pauses) > 200
    assert (pauses.area == "nest").all()
    steps = (pauses.t1 - pauses.t0).to_numpy() / CFG.tau_c
    assert np.abs(steps - np.round(steps)).max() < 1e-6  # whole control steps
    k = np.round(steps)
    assert k.min() >= 1
    p = CFG.tau_c / mean
    # mean of a geometric law: 1 / p steps, within three standard errors
    se = math.sqrt((1 - p) / p**2 / len(k))
    assert abs(k.mean() - 1 / p) < 3 * se
    # reads of committed robots happen when a pause ends
    committed_reads = msg[msg.reader_state != "U"]
    ends = set(np.round(pauses.t1, 9))
    assert len(committed_reads) > 20
    assert np.isin(np.round(committed_reads.t, 9), list(ends)).mean() > 0.9
    # and without the option there are no pauses at all
    plain = recorded_run(14, t_max=3000.0)["segments"]
    still = plain[(plain.kind == "rotate") & (plain.heading0 == plain.heading1)
                  & (plain.t1 - plain.t0 > 1e-9)]
    assert len(still) < 0.02 * len(pauses)
