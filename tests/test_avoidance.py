"""Collision avoidance (docs/model.md §2, option avoidance)."""

from __future__ import annotations

import numpy as np
import pytest

from abm.avoidance import _rows
from abm.behaviour import HOMING_TRIP, LOOP, TO_NEST, WALKING
from abm.config import default_config
from abm.motion import N_COLUMNS, STRAIGHT
from abm.simulation import Simulation, run
from analysis.trajectories import positions_of

D = default_config().avoid_distance


def straight(t0, t1, x0, y0, vx, vy):
    row = np.zeros((1, N_COLUMNS))
    row[0] = (t0, t1, x0, y0, 0.0, vx, vy, 0.0, STRAIGHT)
    return row


def test_head_on_approach_is_predicted_at_the_exact_instant():
    sim = Simulation(default_config().replace(avoidance=True), 0)
    av = sim.avoidance
    a = straight(0.0, 20.0, -0.5, 0.0, 0.1, 0.0)
    b = straight(0.0, 20.0, 0.5, 0.0, -0.1, 0.0)
    when = av.first_approach(_rows(a, 0.0, 10.0), _rows(b, 0.0, 10.0), 0.0, 10.0)
    assert when == pytest.approx((1.0 - D) / 0.2, abs=1e-12)
    # moving apart, or passing wide, never triggers
    c = straight(0.0, 20.0, 0.5, 0.0, 0.1, 0.0)
    assert av.first_approach(_rows(a, 0.0, 2.0), _rows(c, 0.0, 2.0), 0.0, 2.0) is None
    wide = straight(0.0, 20.0, 0.5, 0.2, -0.1, 0.0)
    assert av.first_approach(_rows(a, 0.0, 10.0), _rows(wide, 0.0, 10.0), 0.0, 10.0) is None
    # already closer than D and getting closer: now
    near = straight(0.0, 20.0, -0.45, 0.0, -0.1, 0.0)
    assert av.first_approach(_rows(a, 0.0, 1.0), _rows(near, 0.0, 1.0), 0.0, 1.0) == 0.0


def test_a_prediction_for_a_robot_that_replanned_never_acts():
    sim = Simulation(default_config().replace(avoidance=True, t_max=250.0), 0)
    sim.run()
    av = sim.avoidance
    fired = av.events
    gen = sim.swarm.generation
    av._fire(0, 1, int(gen[0]) - 1, int(gen[1]))  # robot 0 has re-planned since
    assert av.events == fired


def test_robots_never_come_closer_than_the_avoidance_distance():
    cfg = default_config().replace(avoidance=True, t_max=600.0, record_trajectories=True)
    result = run(cfg, 3)
    seg = result.tables["segments"].to_pandas()
    n = cfg.n_robots
    i, j = np.triu_indices(n, 1)
    times = np.arange(0.0, 600.0, 0.02)
    xy = np.array([positions_of(seg, r, times) for r in range(n)])  # (n, 2, t)
    dist = np.hypot(xy[i, 0] - xy[j, 0], xy[i, 1] - xy[j, 1])  # (pairs, t)
    start = dist[:, 0]
    assert start.min() >= 2 * cfg.body_radius - 1e-12  # bodies never start overlapping
    # a pair that starts closer than D never gets closer; every other pair stays >= D
    floor = np.minimum(start, D) - 1e-9
    assert (dist.min(axis=1) >= floor).all()
    # a pair that starts apart never comes within D; one that starts closer, once it has
    # separated to D, never comes closer again
    apart = start >= D
    assert apart.sum() > 1000 and (dist[apart] >= D - 1e-9).all()
    close = np.flatnonzero(~apart)
    assert len(close) > 0
    for p in close:
        out = np.flatnonzero(dist[p] >= D)
        if len(out):
            assert (dist[p, out[0]:] >= D - 1e-9).all()
    # pairs do come near: the bound is reached, not avoided by staying far apart
    assert (dist.min(axis=1) < D + 0.02).sum() > 50
    # and the swarm still forages
    assert result.summary["n_a_end"] + result.summary["n_b_end"] > 0


def test_avoidance_runs_are_deterministic():
    cfg = default_config().replace(avoidance=True, t_max=300.0)
    a, b = run(cfg, 5), run(cfg, 5)
    assert a.tables["snapshots"].equals(b.tables["snapshots"])
    assert a.tables["commitment_events"].equals(b.tables["commitment_events"])


def _avoiding(visit: str, t_max: float, seed: int = 3) -> Simulation:
    cfg = default_config().replace(game="none", p_rho=0.7, p_sigma=0.7, t_max=t_max,
                                   avoidance=True, avoid_visit=visit)
    return Simulation(cfg, seed)


def test_avoid_visit_end_makes_the_visit_where_the_manoeuvre_left_the_robot():
    """Option avoid_visit: end (docs/model.md §2.6). Every resume of a homing explorer or
    a robot bound for the nest that finds itself inside the nest ends its nest visit there
    and then (the nest's visit_end at that instant, then exploring or its loop); outside,
    or under the default, the trip resumes and no visit ends at a resume."""
    seen = {}
    for visit in ("end", "resume"):
        sim = _avoiding(visit, 700.0)
        beh, nest = sim.behaviour, sim.behaviour.nest
        ends, resumes = [], []
        real_end, real_resume = nest.visit_end, beh.resume

        def visit_end(r, t, reads, real_end=real_end, ends=ends):
            ends.append((r, t))
            return real_end(r, t, reads)

        def resume(r, t, x, y, h, real_resume=real_resume, beh=beh, resumes=resumes):
            before = int(beh.activity[r])
            plan = real_resume(r, t, x, y, h)
            resumes.append((r, t, x * x + y * y < 0.3**2, before, int(beh.activity[r])))
            return plan

        nest.visit_end, beh.resume = visit_end, resume
        sim.run()
        seen[visit] = (set(ends), resumes)
    ends, resumes = seen["end"]
    homing_in = [(r, t, after) for r, t, inside, before, after in resumes
                 if inside and before in (HOMING_TRIP, TO_NEST)]
    assert len(homing_in) > 20
    assert all((r, t) in ends for r, t, _ in homing_in)
    assert all(after in (WALKING, LOOP) for _, _, after in homing_in)
    outside = [(r, t) for r, t, inside, before, _ in resumes if not inside
               and before == HOMING_TRIP]
    assert outside and not any(key in ends for key in outside)
    ends, resumes = seen["resume"]
    assert not any((r, t) in ends for r, t, *_ in resumes)
    assert any(inside and before == HOMING_TRIP == after
               for _, _, inside, before, after in resumes)


def test_avoid_visit_end_undoes_the_jam_of_homing_robots_at_the_nest():
    """Under the rule of docs/model.md §2.6 homing robots jam at the nest (most of the swarm
    homing, none in the sources: docs/results_avoidance.md); ending the visit where a
    manoeuvre leaves a robot lets the swarm forage as without avoidance."""
    counts = {}
    for visit in ("resume", "end"):
        sim = _avoiding(visit, 1500.0)
        sim.run()
        homing = int((sim.behaviour.activity == HOMING_TRIP).sum())
        _, n_a, n_b = sim.swarm.counts()
        counts[visit] = (homing, n_a + n_b)
    assert counts["resume"][0] >= 35 and counts["resume"][1] <= 10, counts
    assert counts["end"][0] <= 10 and counts["end"][1] >= 20, counts
