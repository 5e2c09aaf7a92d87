"""Environments that change, robots and channels that fail (abm/environment.py,
docs/model.md §16): K sources, depletion, source events, failures, message loss and missed
source entries, checked on runs and constructed scenes."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import stats

from abm.config import ConfigError, default_config
from abm.environment import Sources
from abm.games.classification import class_weights
from abm.simulation import Simulation, run
from analysis.trajectories import positions_of
from tests.scenes import scene

CFG = default_config()
THREE = [[-2.5, 0.0, 0.3], [2.5, 0.0, 0.3], [0.0, 2.5, 0.3]]


def tables(config, seed):
    result = run(config, seed)
    return result, {k: v.to_pandas() for k, v in result.tables.items()}


# ---------------------------------------------------------------------------- K sources
@pytest.fixture(scope="module")
def three():
    cfg = CFG.replace(sources=THREE, game="spatial", p_s=0.002, t_max=5000.0,
                      stop_at_convergence=False, record_trajectories=True)
    return tables(cfg, 3)


def test_with_three_sources_each_is_discovered_at_its_edge_and_recruited_to(three):
    _, t = three
    ev, seg = t["commitment_events"], t["segments"]
    disc = ev[ev.cause == "discovery"]
    assert set(disc.new_state) == {"A", "B", "C"}
    for row in disc.groupby("new_state", observed=True).head(3).itertuples():
        cx, cy, r = THREE["ABC".index(row.new_state)]
        x, y = positions_of(seg, row.robot, [row.t])
        assert math.hypot(x[0] - cx, y[0] - cy) == pytest.approx(r, abs=1e-9)
    assert "C" in set(ev[ev.cause == "recruitment"].new_state)
    assert set(seg.area.dropna()) == {"nest", "A", "B", "C"}


def test_with_three_sources_words_and_snapshots_count_per_source(three):
    _, t = three
    words, snap, events = t["words"], t["snapshots"], t["word_events"]
    assert set(words.source) <= {"A", "B", "C"} and "C" in set(words.source)
    # words present per source at the last snapshot, recomputed from the word events
    last = snap.iloc[-1]
    gone = set(events[events.event == "extinct"].word)
    alive = words[~words.word.isin(gone)]
    expected = [int((alive.source == s).sum()) for s in "ABC"]
    assert list(last.n_words_by_source) == expected
    assert list(last.n_by_source) == [int(last.n_a), int(last.n_b),
                                      int(50 - last.n_a - last.n_b - last.n_u)]
    assert last.n_words == sum(expected)


def test_class_weights_with_ties_among_three_sources():
    # a letter read at a three-way tie is O with probability 1/3
    w = class_weights("C", ("A", "B", "C"), "A", "A")
    assert w["OO"] == pytest.approx(1 / 3) and w["XO"] == pytest.approx(2 / 3)
    # a source not among the tied ones is never O
    assert class_weights("C", ("A", "B"), "A", "A")["XO"] == 1.0
    # both letters at the same three-way tie: one draw for both
    same = class_weights("B", ("A", "B", "C"), "B", ("A", "B", "C"))
    assert same == pytest.approx({"OO": 1 / 3, "OX": 0.0, "XO": 0.0, "XX": 2 / 3})
    cross = class_weights("A", ("A", "B", "C"), "B", ("A", "B", "C"))
    assert cross == pytest.approx({"OO": 0.0, "OX": 1 / 3, "XO": 1 / 3, "XX": 1 / 3})
    # and with two sources, the paper's rule
    assert class_weights("A", "tie", "B", "tie") == {"OO": 0.0, "OX": 0.5, "XO": 0.5,
                                                    "XX": 0.0}


def test_sources_must_be_disjoint_and_events_must_name_present_sources():
    with pytest.raises(ConfigError, match="areas A and C overlap"):
        CFG.replace(sources=[[-2.5, 0, 0.3], [2.5, 0, 0.3], [-2.2, 0.2, 0.3]])
    with pytest.raises(ConfigError, match="no source 'C'"):
        CFG.replace(source_events=[{"t": 10.0, "action": "remove", "source": "C"}])
    with pytest.raises(ConfigError, match="time order"):
        CFG.replace(source_events=[{"t": 20.0, "action": "remove", "source": "A"},
                                   {"t": 10.0, "action": "remove", "source": "B"}])


# ---------------------------------------------------------------------------- depletion
def test_a_source_stock_regrows_linearly_up_to_its_capacity():
    sim = Simulation(CFG.replace(source_capacity=3.0, source_regrowth=0.5), 0)
    src: Sources = sim.sources
    x, y = -2.5, 0.0
    assert [src.take(1, 10.0, x, y) for _ in range(4)] == [True, True, True, False]
    assert src.level(1, 11.0) == pytest.approx(0.5)
    assert src.take(1, 12.0, x, y) and src.level(1, 12.0) == pytest.approx(0.0)
    assert src.level(1, 1000.0) == 3.0  # never beyond the capacity
    assert src.level(2, 500.0) == 3.0  # the other source untouched
    assert not src.take(1, 12.0, 0.0, 0.0)  # a point outside the source finds nothing


def test_committed_robots_abandon_a_depleted_source_and_explore():
    cfg = CFG.replace(source_capacity=100.0, t_max=3000.0, record_trajectories=True)
    sim = Simulation(cfg, 5)
    sim.run()
    result_ev = [e for e in sim.commitments.events if e.cause == "depletion"]
    assert len(result_ev) > 20
    assert all(e.old != 0 and e.new == 0 for e in result_ev)
    # no unit beyond the capacity was ever taken: 2 sources x 100 units
    assert sim.sources.taken == 200
    # a robot abandons only once its source is empty
    assert min(e.t for e in result_ev) > 200.0
    assert max(sim.sources.levels(3000.0)) < 1.0


# ---------------------------------------------------------------------------- events
@pytest.fixture(scope="module")
def changing():
    cfg = CFG.replace(p_sigma=0.1, t_max=6000.0, record_trajectories=True,
                      source_events=[{"t": 2000.0, "action": "remove", "source": "B"},
                                     {"t": 3000.0, "action": "add", "x": 0.0, "y": 2.5,
                                      "radius": 0.3}])
    return tables(cfg, 2)


def test_a_removed_source_is_left_and_never_discovered_again(changing):
    _, t = changing
    ev, seg, snap = t["commitment_events"], t["segments"], t["snapshots"]
    assert not ((ev.new_state == "B") & (ev.t > 2000.0)).any()
    left = ev[(ev.old_state == "B") & (ev.t > 2000.0)]
    assert len(left) > 3 and set(left.cause) <= {"depletion", "cross_inhibition"}
    after = snap[snap.t >= 2600.0]
    assert all(n[1] == 0 for n in after.n_by_source)  # everyone has left B within 600 s
    assert not ((seg.area == "B") & (seg.t0 >= 2000.0)).any()
    assert ((seg.area == "B") & (seg.t1 <= 2000.0)).any()


def test_an_added_source_is_discovered_only_after_it_appears(changing):
    _, t = changing
    ev, seg, snap = t["commitment_events"], t["segments"], t["snapshots"]
    found = ev[(ev.new_state == "C") & (ev.cause == "discovery")]
    assert len(found) >= 1 and (found.t > 3000.0).all()
    assert not ((seg.area == "C") & (seg.t1 <= 3000.0)).any()
    assert list(snap.iloc[-1].present_sources) == [True, False, True]


# ---------------------------------------------------------------------------- failures
def test_failed_robots_stop_and_play_no_more():
    cfg = CFG.replace(game="classic", p_s=0.002, t_max=2500.0, stop_at_convergence=False,
                      failure_fraction=0.2, failure_at=800.0, record_trajectories=True)
    result, t = tables(cfg, 6)
    seg, games, msg, snap = t["segments"], t["games"], t["messages"], t["snapshots"]
    late = seg[seg.t0 >= 800.0]
    moving_after = ((late.x1 - late.x0).abs() + (late.y1 - late.y0).abs()).groupby(
        late.robot).max() > 0
    stopped = set(moving_after.index[~moving_after])
    assert len(stopped) == 10  # 20 % of 50
    late = games[games.t > 800.0]
    assert not (late.speaker.isin(stopped) | late.hearer.isin(stopped)).any()
    assert not msg[msg.t > 800.0][["reader", "sender"]].isin(stopped).any().any()
    assert (snap[snap.t >= 800.0].n_failed == 10).all()
    assert (snap[snap.t < 800.0].n_failed == 0).all()
    assert (snap.n_a + snap.n_b + snap.n_u + snap.n_failed == 50).all()


# ---------------------------------------------------------------------------- channels
def test_each_reception_of_a_broadcast_is_lost_with_the_message_loss_probability():
    positions = [(0.0, 0.0)] + [(0.05 * math.cos(a), 0.05 * math.sin(a))
                                for a in np.linspace(0, 2 * math.pi, 40, endpoint=False)]
    sim = scene(positions, game="classic", message_loss=0.3)
    speaking = sim.speaking
    for k in range(200):
        speaking.step(300.0 + k * 0.1, [0])
    heard = len(speaking.log)
    trials = 200 * 40
    assert stats.binomtest(heard, trials, 0.7).pvalue > 1e-3
    assert abs(heard / trials - 0.7) < 0.03


def test_a_missed_source_entry_is_no_discovery():
    """Every source entry of an uncommitted robot after warm-up is a discovery, unless
    missed with probability area_detection_noise (then it crosses the source uncommitted)."""
    def missed_and_discovered(noise):
        _, t = tables(CFG.replace(t_max=3000.0, record_trajectories=True, p_read=0.0,
                                  area_detection_noise=noise), 7)
        seg, ev = t["segments"], t["commitment_events"]
        seg = seg.sort_values(["robot", "t0"])
        prev_area = seg.groupby("robot").area.shift()
        missed = seg[seg.area.isin(["A", "B"]) & prev_area.isna() & (seg.t0 > 200.0)
                     & (seg.state == "U") & (seg.kind == "straight")]
        return len(missed), int((ev.cause == "discovery").sum())

    missed, found = missed_and_discovered(0.0)
    assert missed == 0 and found > 10
    missed, found = missed_and_discovered(0.5)
    assert missed + found > 40
    assert stats.binomtest(missed, missed + found, 0.5).pvalue > 1e-3
