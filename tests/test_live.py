"""A run watched while it is simulated: ``Simulation.tables_so_far``, ``abm run --live``.

The tables so far against the whole run's (the rows before the instant reached, the
segments cut there, nothing changed for the rest of the run); the live chunks against
the recorded run's chunk for the same config and seed (the same simulation: the same
segments, events, commitments, snapshots, failures); pausing stops the simulated time;
the command line; the live page in headless Chromium. No assertion on wall-clock
durations: waits have generous timeouts and end on the awaited state.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from abm.config import build_experiment
from abm.simulation import Simulation, run
from tests.test_view_sources import SPEC

EVENT_TABLES = {"games": "t", "words": "t_created", "commitment_events": "t",
                "snapshots": "t", "word_events": "t", "first_words": "t", "messages": "t"}


@pytest.fixture(scope="module")
def spec():
    return build_experiment(dict(SPEC), "k3", seeds=1).run_specs()[0]


@pytest.fixture(scope="module")
def whole(spec):
    return {k: t.to_pandas() for k, t in run(spec.config, spec.seed, spec.experiment)
            .tables.items()}


def summary_of(spec, sim):
    return {"run_id": spec.run_id, "experiment": spec.experiment, "seed": spec.seed,
            "status": "running", "t_end": sim.env.now, "config": spec.config.to_dict()}


# ------------------------------------------------------------------ tables_so_far
def test_tables_so_far_are_the_runs_tables_up_to_the_instant_reached(spec, whole):
    sim = Simulation(spec.config, spec.seed)
    with pytest.raises(RuntimeError, match="not started"):
        sim.tables_so_far(spec.run_id, summary_of(spec, sim))
    sim.run(until=0.0)  # started, nothing simulated yet
    first = sim.tables_so_far(spec.run_id, summary_of(spec, sim))
    assert first["segments"].num_rows == 0 and first["snapshots"].num_rows == 0
    t = 650.0
    assert sim.run(until=t) == t
    part = {k: v.to_pandas() for k, v in sim.tables_so_far(spec.run_id,
                                                           summary_of(spec, sim)).items()}
    assert part["runs"].status[0] == "running"
    for name, column in EVENT_TABLES.items():
        p, w = part[name], whole[name]
        assert len(p) and p[column].max() <= t, name
        pd.testing.assert_frame_equal(p[p[column] < t].reset_index(drop=True),
                                      w[w[column] < t].reset_index(drop=True), obj=name)
    # segments: every one started before t, those going on cut at t
    ps, ws = part["segments"], whole["segments"]
    ws = ws[ws.t0 < t].reset_index(drop=True)
    assert len(ps) == len(ws) and ps.t1.max() == t
    same = ["robot", "t0", "x0", "y0", "heading0", "kind", "state", "area"]
    pd.testing.assert_frame_equal(ps[same], ws[same])
    assert np.array_equal(ps.t1, np.minimum(ws.t1, t))
    cut = ws.t1 > t
    assert cut.sum() >= 40  # (most robots are mid-segment)
    frac = (t - ws.t0[cut]) / (ws.t1[cut] - ws.t0[cut])
    assert np.allclose(ps.x1[cut], ws.x0[cut] + (ws.x1[cut] - ws.x0[cut]) * frac, atol=1e-9)
    assert np.array_equal(ps.t1[~cut], ws.t1[~cut]) and np.array_equal(ps.x1[~cut], ws.x1[~cut])
    # since: only rows that end before it are left out
    later = sim.tables_so_far(spec.run_id, summary_of(spec, sim), since=600.0)
    later = later["segments"].to_pandas()
    kept = ps[ps.t1 >= 600.0].reset_index(drop=True)
    assert len(later) < len(ps)
    pd.testing.assert_frame_equal(later[later.t1 >= 600.0].reset_index(drop=True), kept)
    # nothing changed: the run goes on to the same end
    sim.run()
    end = {k: v.to_pandas() for k, v in sim.tables(spec.run_id, summary_of(spec, sim)).items()}
    for name in (*EVENT_TABLES, "segments", "categories"):
        if name in whole:
            pd.testing.assert_frame_equal(end[name], whole[name], obj=name)
    after = sim.tables_so_far(spec.run_id, summary_of(spec, sim))  # at the end: the tables
    pd.testing.assert_frame_equal(after["segments"].to_pandas(), whole["segments"])
