"""The minimal naming game, classic and spatial (docs/model.md §5 to §7), on constructed scenes
and statistically."""

from __future__ import annotations

import math

import numpy as np
import pytest

from abm.config import default_config
from abm.simulation import run
from tests.scenes import give, scene

T = 500.0  # after warm-up
NEAR = 0.1  # well within d_comm = 0.2
FAR = 1.0


def words_of(sim):
    return [sorted(inv) for inv in sim.game.inventory]


def seed_words(sim, n_words: int, robot: int = 0) -> list[int]:
    """Create words in a robot's inventory, then clear it (for scenes that need words)."""
    game = sim.game
    made = []
    for _ in range(n_words):
        made.append(game.create_word(robot, 1.0, "speaking", -1.0, 0.0))
    return made


# ---------------------------------------------------------------------------------------
# rules on constructed scenes
# ---------------------------------------------------------------------------------------
def test_known_word_collapses_the_hearers_inventory_and_the_speaker_never_changes():
    sim = scene([(0, 0), (NEAR, 0)], game="classic")
    g = sim.game
    w1 = g.create_word(0, 1.0, "speaking", -1, 0)
    w2 = g.create_word(1, 1.0, "speaking", -1, 0)
    give(g, 1, w1)
    give(g, 0, w2)  # speaker holds two words; whichever it says, the hearer knows it
    sim.speaking.step(T, [0])
    said = sim.speaking.log[-1][3]
    assert words_of(sim) == [[w1, w2], [said]]
    assert sim.speaking.log[-1][4] == "success"


def test_unknown_word_is_added_and_the_speaker_keeps_its_inventory():
    sim = scene([(0, 0), (NEAR, 0)], game="classic")
    g = sim.game
    w1 = g.create_word(0, 1.0, "speaking", -1, 0)
    w2 = g.create_word(1, 1.0, "speaking", -1, 0)
    sim.speaking.step(T, [0])
    assert words_of(sim) == [[w1], [w1, w2]]
    assert sim.speaking.log[-1][2:5] == (1, w1, "failure")


def test_robots_out_of_range_do_not_hear():
    sim = scene([(0, 0), (0.19, 0), (0.21, 0)], game="classic")
    g = sim.game
    w = g.create_word(0, 1.0, "speaking", -1, 0)
    sim.speaking.step(T, [0])
    assert words_of(sim) == [[w], [w], []]


def test_with_two_speakers_in_range_the_hearer_plays_exactly_one_game():
    chosen = []
    for seed in range(400):
        sim = scene([(-0.05, 0), (0.05, 0), (0, 0.05)], game="classic", seed=seed)
        g = sim.game
        wa = g.create_word(0, 1.0, "speaking", -1, 0)
        wb = g.create_word(1, 1.0, "speaking", -1, 0)
        sim.speaking.step(T, [0, 1])
        rows = [row for row in sim.speaking.log if row[2] == 2]
        assert len(rows) == 1  # one game for the hearer, whatever it received
        assert len(sim.speaking.log) == 1  # speakers do not hear in the step they speak
        chosen.append(rows[0][1])
        assert words_of(sim)[2] == [wa if rows[0][1] == 0 else wb]
    assert 0.43 < np.mean(np.array(chosen) == 0) < 0.57  # chosen uniformly


def test_every_broadcast_of_a_step_is_delivered_before_any_hearer_resolves():
    sim = scene([(0, 0), (NEAR, 0)], game="classic", hear_while_speaking=True)
    g = sim.game
    w0 = g.create_word(0, 1.0, "speaking", -1, 0)
    w1 = g.create_word(1, 1.0, "speaking", -1, 0)
    sim.speaking.step(T, [0, 1])
    # each heard the other's word as it was before the step, and added it
    assert words_of(sim) == [[w0, w1], [w0, w1]]
    assert {(row[1], row[3]) for row in sim.speaking.log} == {(0, w0), (1, w1)}


def test_classic_creates_only_when_speaking_with_an_empty_inventory():
    sim = scene([(-2.0, 0.5), (FAR, FAR)], game="classic")
    g = sim.game
    sim.speaking.step(T, [0])
    assert len(g.words) == 1 and words_of(sim)[0] == [0]
    assert g.words[0][3] == 1 and g.words[0][5] == "speaking"  # near source A
    sim.speaking.step(T + 0.1, [0])
    assert len(g.words) == 1  # a speaker with a word does not create
    g.on_source_entry(1, T, 2, 2.2, 0.0)  # source entries create nothing in classic
    assert len(g.words) == 1 and words_of(sim)[1] == []


def test_spatial_creates_only_on_source_entry_with_an_empty_inventory_and_never_speaks_empty():
    sim = scene([(0, 0), (NEAR, 0)], game="spatial")
    g = sim.game
    sim.speaking.step(T, [0])
    assert g.words == [] and sim.speaking.log == []  # an empty speaker stays silent
    g.on_source_entry(0, 100.0, 1, -2.2, 0.0)  # during warm-up: nothing
    assert g.words == []
    g.on_source_entry(0, T, 2, 2.2, 0.0)
    assert len(g.words) == 1 and g.words[0][3] == 2 and g.words[0][5] == "source_entry"
    g.on_source_entry(0, T + 1, 1, -2.2, 0.0)  # not empty any more: no new word
    assert len(g.words) == 1
    assert g.watches_entry(1, 2, 2.2, 0.0) and not g.watches_entry(0, 2, 2.2, 0.0)
    sim.speaking.step(T + 2, [0])
    assert words_of(sim) == [[0], [0]]


def test_first_word_origin_records_created_or_received_and_the_commitment():
    sim = scene([(0, 0), (NEAR, 0), (0, NEAR)], states=[1, 0, 2], game="spatial")
    g = sim.game
    g.on_source_entry(0, T, 1, -2.2, 0.0)
    sim.speaking.step(T + 1, [0])
    origins = {row[0]: row[3:] for row in g.first_words}
    assert origins == {0: ("Cr", "Co"), 1: ("Re", "Un"), 2: ("Re", "Co")}


def test_words_are_associated_with_the_source_nearest_their_creator():
    sim = scene([(0, 0)], game="classic")
    g = sim.game
    assert g.word_source[g.create_word(0, 1.0, "speaking", -0.01, 3.0)] == 1
    assert g.word_source[g.create_word(0, 1.0, "speaking", 0.01, -3.0)] == 2
    ties = [g.word_source[g.create_word(0, 1.0, "speaking", 0.0, 1.0)] for _ in range(400)]
    assert 0.42 < np.mean(np.array(ties) == 1) < 0.58  # exact ties: a fair coin


def test_convergence_is_every_inventory_the_same_single_word():
    sim = scene([(0, 0), (NEAR, 0), (0, NEAR)], game="classic")
    g = sim.game
    w = g.create_word(0, 1.0, "speaking", -1, 0)
    g.begin_step(T)
    give(g, 1, w)
    g.end_step(T)
    assert not g.converged  # robot 2 is still empty
    sim.speaking.step(T + 0.1, [0])
    assert g.converged and g.t_converged == pytest.approx(T + 0.1)


# ---------------------------------------------------------------------------------------
# speaking steps
# ---------------------------------------------------------------------------------------
def test_speaking_steps_give_every_robot_p_s_per_control_step():
    """Swarm-level geometric waits plus conditional speakers = independent Bernoulli(P_s)
    per robot and step."""
    p, n = 0.02, 10
    sim = scene([(0, 0)] * n, game="classic", p_s=p)
    sp = sim.speaking
    steps = 200_000
    total = np.zeros(n)
    n_steps = 0
    hist = np.zeros(n + 1)
    k = 0
    while k < steps:
        k += sp.u.steps(sp.q)
        if k >= steps:
            break
        who = sp.speakers()
        assert len(set(who)) == len(who) and all(0 <= w < n for w in who)
        total[who] += 1
        hist[len(who)] += 1
        n_steps += 1
    assert total / steps == pytest.approx(np.full(n, p), rel=0.06)
    # speakers per speaking step: Binomial(n, p) conditioned on >= 1
    from scipy import stats

    expected = stats.binom.pmf(np.arange(n + 1), n, p)
    expected[0] = 0
    expected /= expected.sum()
    assert hist[1] / n_steps == pytest.approx(expected[1], abs=0.01)
    assert hist[2] / n_steps == pytest.approx(expected[2], abs=0.01)


@pytest.mark.parametrize("n, p", [(1000, 0.001), (60, 0.03), (3, 0.4)])
def test_speakers_take_the_draws_of_a_choice_without_replacement(n, p):
    """A step's later speakers were ``choice(later, extra, replace=False)``; one extra
    speaker is now one bounded integer draw: the same speakers and the same stream."""
    sim = scene([(0, 0)] * n, game="classic", p_s=p)
    sp = sim.speaking
    twin = np.random.default_rng()
    extras = set()
    for _ in range(3000):
        at = sp.u.tell()
        u = sp.u.next()  # (the buffer refills from the same generator)
        sp.u.seek(at)  # the first speaker's uniform, read again by speakers()
        twin.bit_generator.state = sp.rng.bit_generator.state
        first = min(max(math.ceil(math.log1p(-u * sp.q) / sp.log1m_p) - 1, 0), n - 1)
        later = n - first - 1
        extra = int(twin.binomial(later, p)) if later else 0
        rest = sorted((twin.choice(later, extra, replace=False) + first + 1).tolist()) \
            if extra else []
        assert sp.speakers() == [first, *rest]
        assert sp.rng.bit_generator.state == twin.bit_generator.state
        extras.add(min(extra, 2))
    assert extras == {0, 1, 2}


@pytest.mark.parametrize("n, p", [(50, 0.002), (1000, 0.001), (60, 0.03), (3, 0.4)])
def test_speaking_steps_drawn_ahead_are_the_steps_drawn_one_by_one(n, p):
    """``Speaking._next_step`` (steps and speakers drawn ahead by
    ``compiled.speaking_draws``, up to a step of several speakers) against ``u.steps(q)``
    then ``speakers()`` step by step, on twin streams: the same steps, the same speakers,
    and the same generator state and buffer position after every step of several
    speakers (where a reception may draw from the stream next)."""
    ahead, alone = (scene([(0, 0)] * n, game="classic", p_s=p).speaking for _ in range(2))
    for sp in (ahead, alone):
        sp._step = 2000
    step, several, chosen = 2000, 0, 0
    for _ in range(6000):
        t, who = ahead._next_step()
        step += alone.u.steps(alone.q)
        assert t == alone.ctx.clock.time_of(step)
        assert who == alone.speakers()
        if len(who) > 1:
            several += 1
            assert not ahead._ahead  # nothing drawn past it
            assert ahead.rng.bit_generator.state == alone.rng.bit_generator.state
            assert ahead.u.tell() == alone.u.tell()
            chosen += len(who) > 2  # (later speakers by a choice without replacement)
    assert several > 20 and chosen > 0


def test_speaking_starts_after_warmup_and_runs_stop_at_convergence():
    result = run(default_config().replace(game="classic", p_s=0.002), 3)
    s = result.summary
    games = result.tables["games"].to_pandas()
    assert games.t.min() > 200.0
    assert s["converged"] and s["t_end"] == pytest.approx(s["t_conv"])
    steps = games.t / 0.1
    assert np.abs(steps - steps.round()).max() < 1e-6  # games happen on the step grid
    last = result.tables["snapshots"].to_pandas().iloc[-1]
    assert last.n_words == 1 and last.n_pw0 == 0


def test_game_edges_are_between_robots_within_d_comm_of_each_other():
    result = run(default_config().replace(game="spatial", p_s=0.002, t_max=3000.0), 4)
    g = result.tables["games"].to_pandas()
    assert len(g) > 500
    dist = np.hypot(g.speaker_x - g.hearer_x, g.speaker_y - g.hearer_y)
    assert dist.max() < 0.2
    assert (g.speaker != g.hearer).all()
    r_nest = np.hypot(g.speaker_x, g.speaker_y) < 0.3
    assert (r_nest == g.speaker_in_nest).all()


# ---------------------------------------------------------------------------------------
# statistics: the well-mixed naming game
# ---------------------------------------------------------------------------------------
def mean_field_games_to_consensus(n: int, seed: int) -> int:
    """Pairwise games between uniformly chosen robots until consensus, through the plug-in."""
    sim = scene([(0, 0)] * n, game="classic", seed=seed)
    g = sim.game
    rng = np.random.default_rng(seed)
    games = 0
    while not g.converged:
        s, h = rng.choice(n, 2, replace=False)
        g.begin_step(float(games))
        message = g.message(int(s), float(games))
        g.hear(int(h), message, int(s), float(games))
        g.end_step(float(games))
        games += 1
    return games


def test_well_mixed_naming_game_converges_in_about_n_to_the_1_5_games():
    sizes = [50, 100, 200, 400, 800]
    means = [np.mean([mean_field_games_to_consensus(n, s) for s in range(8)]) for n in sizes]
    exponent = np.polyfit(np.log(sizes), np.log(means), 1)[0]
    # the mean-field law t ~ N^1.5 is asymptotic; at these sizes the listener-only game
    # fits 1.3 to 1.4 (a voter-like or speaker-updating rule would fall outside)
    assert 1.2 < exponent < 1.6, (means, exponent)


def test_well_mixed_swarm_reaches_consensus_in_the_engine():
    cfg = default_config().replace(game="classic", d_comm=100.0, p_s=0.002, t_max=3000.0)
    s = run(cfg, 0).summary
    assert s["converged"] and s["t_conv"] < 1000.0


@pytest.mark.parametrize("mode", ["hear", "none"])
def test_uncommitted_play_silences_uncommitted_speakers_and_hearers(mode):
    """Option uncommitted_play (docs/model.md §12.2): `hear`: uncommitted robots never
    speak (nor create words by speaking); `none`: they neither speak nor hear."""
    from abm.simulation import run

    cfg = default_config().replace(game="classic", p_s=0.002, t_max=3000.0,
                                   uncommitted_play=mode, stop_at_convergence=False)
    tables = {k: v.to_pandas() for k, v in run(cfg, 4).tables.items()}
    games, words = tables["games"], tables["words"]
    assert len(games) > 200
    assert (games.speaker_state != "U").all()
    assert (words.creator_state != "U").all()
    if mode == "none":
        assert (games.hearer_state != "U").all()
    else:
        assert (games.hearer_state == "U").sum() > 20
    # the default lets them do both
    plain = run(default_config().replace(game="classic", p_s=0.002, t_max=3000.0), 4)
    assert (plain.tables["games"].to_pandas().speaker_state == "U").sum() > 20


@pytest.mark.parametrize("n_sources", [2, 3, 5])
def test_snapshot_counts_are_the_numpy_counts(n_sources):
    """``compiled.naming_census`` (``NamingGame.snapshot``'s counts in one pass) against
    the numpy expressions it replaced, on random inventories and states."""
    from abm import compiled
    from abm.swarm import UNCOMMITTED

    rng = np.random.default_rng(n_sources)
    for _ in range(200):
        n = int(rng.integers(1, 80))
        words_of = rng.integers(0, 3, (n, n_sources + 1)) * (rng.random((n, n_sources + 1))
                                                             < 0.4)
        state = rng.integers(0, n_sources + 1, n).astype(np.int8)
        counts = np.zeros(n_sources + 1, dtype=np.int64)
        holders = np.zeros(n_sources + 1, dtype=np.int64)
        p_m, p_s = compiled.naming_census(words_of, state, UNCOMMITTED, counts, holders)
        has = words_of > 0
        committed = state != UNCOMMITTED
        own = has[np.arange(n), state] & committed
        assert p_m == int(own.sum())
        assert p_s == int((committed & (has[:, 1:].sum(axis=1) > own)).sum())
        assert counts.tolist() == np.bincount(state, minlength=n_sources + 1).tolist()
        assert holders.tolist() == has.sum(axis=0).tolist()
