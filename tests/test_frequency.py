"""Frequency-biased speaking and quorum sensing (docs/model.md §15) on constructed scenes,
and the speed-up of frequency-biased speaking in a well-mixed naming game."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import stats

from abm.config import ConfigError, default_config, identity
from abm.games.frequency import QuorumWindow, WordCounts, weighted_index
from abm.simulation import run
from tests.scenes import give, scene

T = 500.0  # after warm-up
NEAR = 0.1
FREQ = {"speaker_choice": "frequency"}


def two_words(sim) -> tuple[int, int]:
    """Two words, created by robot 0 far away (its inventory then holds both)."""
    g = sim.game
    return (g.create_word(0, 1.0, "speaking", -1.0, 0.0),
            g.create_word(0, 1.0, "speaking", -1.0, 0.0))


def spoken(sim, robot: int, counts: dict[int, float], draws: int) -> list[int]:
    """What ``robot`` says over ``draws`` speaking turns, its counts reset before each."""
    g = sim.game
    said = []
    for _ in range(draws):
        g.counts.counts[robot] = dict(counts)
        said.append(g.message(robot, T))
    return said


# ---------------------------------------------------------------------------------------
# the speaking law
# ---------------------------------------------------------------------------------------
def test_counts_3_to_1_with_exponent_1_are_spoken_3_to_1():
    sim = scene([(0, 0)], game="classic", **FREQ)
    w1, w2 = two_words(sim)
    said = spoken(sim, 0, {w1: 3.0, w2: 1.0}, 4000)
    k = said.count(w1)
    assert set(said) == {w1, w2}
    assert stats.binomtest(k, len(said), 0.75).pvalue > 1e-3
    assert stats.binomtest(k, len(said), 0.5).pvalue < 1e-12  # not uniform


def test_the_exponent_sharpens_the_law_and_a_large_one_says_the_most_frequent():
    sim = scene([(0, 0)], game="classic", speaker_choice="frequency", speaker_exponent=2.0)
    w1, w2 = two_words(sim)
    said = spoken(sim, 0, {w1: 3.0, w2: 1.0}, 3000)
    assert stats.binomtest(said.count(w1), len(said), 0.9).pvalue > 1e-3
    sim = scene([(0, 0)], game="classic", speaker_choice="frequency", speaker_exponent=60.0)
    w1, w2 = two_words(sim)
    w3 = sim.game.create_word(0, 1.0, "speaking", -1.0, 0.0)
    assert set(spoken(sim, 0, {w1: 3.0, w2: 1.0, w3: 2.0}, 500)) == {w1}
    # a tie at the top: the tied words equally often, never the other one
    said = spoken(sim, 0, {w1: 3.0, w2: 1.0, w3: 3.0}, 2000)
    assert set(said) == {w1, w3}
    assert stats.binomtest(said.count(w1), len(said), 0.5).pvalue > 1e-3


def test_exponent_0_is_the_uniform_choice_draw_for_draw():
    """Frequency-biased speaking with exponent 0 weighs every word alike and draws exactly
    where the uniform choice draws: the same run, table for table."""
    base = default_config().replace(game="classic", p_s=0.002, t_max=2500.0)
    plain = run(base, 5).tables
    flat = run(base.replace(speaker_choice="frequency", speaker_exponent=0.0), 5).tables
    for name in ("games", "words", "word_events", "snapshots"):
        assert plain[name].drop(["run_id"]).equals(flat[name].drop(["run_id"])), name
    biased = run(base.replace(speaker_choice="frequency"), 5).tables
    assert not plain["games"].drop(["run_id"]).equals(biased["games"].drop(["run_id"]))


def test_weighted_index_follows_the_cumulative_weights():
    assert [weighted_index([1.0, 0.0, 3.0], u) for u in (0.0, 0.24, 0.25, 0.99)] == [0, 0, 2, 2]
    assert [weighted_index([0.0, 0.0], u) for u in (0.1, 0.6)] == [0, 1]  # all zero: uniform
    assert weighted_index([0.0, 2.0, 0.0], 0.999999) == 1  # a zero weight is never chosen


# ---------------------------------------------------------------------------------------
# what raises a count, the decay, dropped words
# ---------------------------------------------------------------------------------------
def test_creating_hearing_and_speaking_each_raise_a_count_by_one():
    sim = scene([(0, 0), (NEAR, 0), (1.0, 1.0)], game="classic", **FREQ)
    g, c = sim.game, sim.game.counts
    sim.speaking.step(T, [0])  # robot 0 creates (1) and speaks (2) its word; 1 hears it
    w = g.inventory[0].copy().pop()
    assert c.counts[0] == {w: 2.0} and c.counts[1] == {w: 1.0}
    sim.speaking.step(T + 1, [0])  # 1 hears it again: a success
    assert c.counts[0] == {w: 3.0} and c.counts[1] == {w: 2.0}
    other = g.create_word(2, T, "speaking", 1.0, 1.0)  # far away: nobody hears
    give(g, 1, other)  # 1 now holds two words; hearing w collapses and forgets `other`
    assert c.counts[1] == {w: 2.0, other: 1.0}
    sim.speaking.step(T + 2, [0])
    assert g.inventory[1] == {w} and c.counts[1] == {w: 3.0}
    assert c.counts[2] == {other: 1.0}


def test_counts_decay_lazily_and_an_old_count_fades():
    sim = scene([(0, 0), (NEAR, 0)], game="classic", speaker_choice="frequency",
                frequency_decay=0.01)
    g, c = sim.game, sim.game.counts
    w_old, w_new = two_words(sim)
    for _ in range(6):  # robot 1 hears w_old six times at T (added, then 5 successes)
        g.hear(1, w_old, 0, T)
    assert c.count(1, w_old, T) == pytest.approx(6.0)
    g.hear(1, w_new, 0, T + 300.0)  # long after: w_new is added with a fresh count of 1
    assert c.count(1, w_old, T + 300.0) == pytest.approx(6.0 * math.exp(-3.0))
    assert c.count(1, w_new, T + 300.0) == pytest.approx(1.0)
    said = spoken(sim, 1, dict(c.counts[1]), 3000)
    p_old = 6.0 * math.exp(-3.0) / (6.0 * math.exp(-3.0) + 1.0)  # 0.23: the old word faded
    assert stats.binomtest(said.count(w_old), len(said), p_old).pvalue > 1e-3
    # without decay the old word keeps its 6 to 1
    sim = scene([(0, 0), (NEAR, 0)], game="classic", **FREQ)
    g = sim.game
    w_old, w_new = two_words(sim)
    for _ in range(6):
        g.hear(1, w_old, 0, T)
    g.hear(1, w_new, 0, T + 300.0)
    assert g.counts.counts[1] == {w_old: 6.0, w_new: 1.0}


def test_the_decay_is_a_common_factor_and_never_changes_a_choice():
    counts = WordCounts(1, exponent=1.0, decay=0.5)
    counts.bump(0, 7, 0.0, 3.0)
    counts.bump(0, 8, 0.0, 1.0)
    before = counts.weights(0, [7, 8])
    counts.count(0, 7, 40.0)  # bring both to t = 40: both shrink by exp(-20)
    assert counts.weights(0, [7, 8]) == pytest.approx(before)
    assert counts.count(0, 8, 40.0) == pytest.approx(math.exp(-20.0))


def test_the_category_game_draws_a_categorys_word_by_the_counts():
    sim = scene([(0.0, 0.0), (0.0, 0.0)], states=[1, 1], game="category", p_sigma=0.0,
                **FREQ)
    g = sim.game
    cat = g._create(0, 0.0, -2.5, 0.0, {3, 4}, "created")
    said = []
    for _ in range(3000):
        g.counts.counts[0] = {3: 1.0, 4: 3.0}
        said.append(g.message(0, T)[0])
    assert stats.binomtest(said.count(4), len(said), 0.75).pvalue > 1e-3
    # hearing counts; a collapse forgets the words the robot no longer holds anywhere
    other = g._create(1, 0.0, -2.5, 0.0, {3, 4, 5}, "created")
    g._create(1, 0.0, 2.5, 0.0, {5}, "created")
    g.counts.counts[1] = {3: 1.0, 4: 2.0, 5: 1.0}
    g.hear(1, (3, -2.5, 0.0, 0.3), 0, T)
    # 3 heard (+1); 4 left every category of robot 1; 5 is still held by its B category
    assert other.words == {3} and g.counts.counts[1] == {3: 2.0, 5: 1.0}
    assert cat.words == {3, 4}


# ---------------------------------------------------------------------------------------
# quorum
# ---------------------------------------------------------------------------------------
def quorum_scene(q: float, window: int = 10, game: str = "classic", **config):
    sim = scene([(0, 0), (NEAR, 0), (1.0, 1.0)], game=game, quorum=q, quorum_window=window,
                **config)
    g = sim.game
    w = g.create_word(2, 1.0, "speaking", 1.0, 1.0)
    return sim, g, w


@pytest.mark.parametrize("game", ["classic", "spatial"])
def test_a_robot_in_quorum_ignores_an_unknown_word_and_logs_it(game):
    sim, g, w = quorum_scene(0.8, game=game)
    give(g, 1, w)
    for _ in range(9):  # 9 of its last 10 games: w
        g.hear(1, w, 2, T)
    assert g.quorum.share(1, w) == 0.9 and g.in_quorum(1)
    new = g.create_word(0, T, "speaking", -1.0, 0.0)
    sim.speaking.step(T + 1, [0])
    assert sim.speaking.log[-1][2:5] == (1, new, "ignored")
    assert g.inventory[1] == {w}  # nothing changed ...
    assert g.quorum.share(1, new) == 0.1  # ... but the game entered its window
    assert g.in_quorum(1)  # 9 x w and 1 x new: w still holds 0.9 of the window
    assert sim.game.hear(1, new, 0, T + 2) == (new, "ignored")
    assert g.quorum.share(1, w) == 0.8 and not g.in_quorum(1)  # 8 of 10: no more above
    assert sim.game.hear(1, new, 0, T + 3) == (new, "failure") and g.inventory[1] == {w, new}


def test_below_the_quorum_an_unknown_word_is_added():
    sim, g, w = quorum_scene(0.9)
    give(g, 1, w)
    for _ in range(9):  # 9 of 10: not above 0.9
        g.hear(1, w, 2, T)
    assert not g.in_quorum(1)
    new = g.create_word(0, T, "speaking", -1.0, 0.0)
    sim.speaking.step(T + 1, [0])
    assert sim.speaking.log[-1][4] == "failure" and g.inventory[1] == {w, new}


def test_a_short_history_is_no_quorum_the_window_counts_the_last_games_only():
    sim, g, w = quorum_scene(0.5, window=4)
    give(g, 1, w)
    g.hear(1, w, 2, T)
    g.hear(1, w, 2, T)  # 2 of a window of 4: not above 1/2, however alone they are
    assert not g.in_quorum(1)
    g.hear(1, w, 2, T)
    assert g.in_quorum(1)
    others = [g.create_word(0, T, "speaking", -1.0, 0.0) for _ in range(2)]
    for o in others:
        assert g.hear(1, o, 0, T) == (o, "ignored")
    # the window now holds w, w, o1, o2: the oldest game of w has left it
    assert list(g.quorum.heard_words[1]) == [w, w, *others] and not g.in_quorum(1)
    assert g.hear(1, others[0], 0, T) == (others[0], "failure")


def test_quorum_1_never_switches():
    sim, g, w = quorum_scene(1.0)
    assert g.quorum is None
    give(g, 1, w)
    for _ in range(50):
        g.hear(1, w, 2, T)
    new = g.create_word(0, T, "speaking", -1.0, 0.0)
    assert g.hear(1, new, 0, T) == (new, "failure")
    window = QuorumWindow(1, 1.0, 3)
    for _ in range(5):
        window.heard(0, 9)
    assert window.share(0, 9) == 1.0 and not window.in_quorum(0) and not window.ignores(0, 8)


def test_the_word_a_robot_senses_is_never_ignored():
    """A robot whose window is full of a word it does not hold adds it when it hears it."""
    sim, g, w = quorum_scene(0.8)
    mine = g.create_word(1, T, "speaking", 1.0, 1.0)
    g.quorum.heard_words[1].extend([w] * 10)
    g.quorum.tally[1][w] = 10
    assert g.inventory[1] == {mine} and g.in_quorum(1)
    assert g.hear(1, w, 2, T) == (w, "failure") and g.inventory[1] == {mine, w}
    third = g.create_word(0, T, "speaking", -1.0, 0.0)
    assert g.hear(1, third, 0, T) == (third, "ignored")


def test_in_quorum_no_word_is_created():
    """Classic: a speaker in quorum with an empty inventory stays silent; spatial: a robot
    in quorum entering a source with an empty inventory creates nothing. (Under the rules
    of docs/model.md §5 an empty inventory has an empty window; the state is built here.)"""
    for game in ("classic", "spatial"):
        for q, creates in ((0.8, False), (1.0, True)):
            sim = scene([(-2.0, 0.0)], game=game, quorum=q, quorum_window=10)
            g = sim.game
            if g.quorum is not None:
                for _ in range(10):
                    g.quorum.heard(0, 99)
            if game == "classic":
                said = g.message(0, T)
                assert (said is not None) == creates
            else:
                g.on_source_entry(0, T, 1, -2.2, 0.0)
            assert (len(g.words) == 1) == creates and bool(g.inventory[0]) == creates


def test_quorum_runs_log_ignored_games_and_change_nothing_for_them():
    cfg = default_config().replace(game="spatial", p_s=0.002, t_max=3000.0, quorum=0.5,
                                   quorum_window=4)
    games = run(cfg, 2).tables["games"].to_pandas()
    ignored = games[games.outcome == "ignored"]
    assert len(ignored) > 20
    assert set(games.outcome) == {"success", "failure", "ignored"}


def test_quorum_is_an_option_of_the_naming_games_and_new_keys_leave_run_ids_alone():
    with pytest.raises(ConfigError, match="quorum"):
        default_config().replace(game="category", quorum=0.8)
    with pytest.raises(ConfigError, match="quorum"):
        default_config().replace(quorum=0.0)
    assert default_config().replace(quorum=0.8).quorum == 0.8  # game none: nothing spoken
    keys = ("speaker_choice", "speaker_exponent", "frequency_decay", "quorum",
            "quorum_window")
    assert not set(keys) & set(identity(default_config().replace(game="classic")))
    assert set(keys) <= set(identity(default_config().replace(
        game="classic", speaker_choice="frequency", speaker_exponent=2.0,
        frequency_decay=0.1, quorum=0.8, quorum_window=5)))


# ---------------------------------------------------------------------------------------
# the well-mixed naming game: frequency-biased speaking needs fewer games
# ---------------------------------------------------------------------------------------
def well_mixed_games(n: int, seed: int, **config) -> int:
    """Games to consensus of the classic game on a complete graph: a uniformly random
    ordered pair (speaker, hearer) per game, through the game's own classes."""
    sim = scene([(0.0, 0.0)] * n, game="classic", seed=seed, **config)
    g = sim.game
    rng = np.random.default_rng(seed)
    games = 0
    while True:
        speakers = rng.integers(n, size=4096)
        hearers = rng.integers(n - 1, size=4096)
        hearers += hearers >= speakers  # never oneself
        for s, h in zip(speakers.tolist(), hearers.tolist(), strict=True):
            t = T + games
            g.begin_step(t)
            g.hear(h, g.message(s, t), s, t)
            g.end_step(t)
            games += 1
            if g.converged:
                return games


def test_frequency_biased_speaking_reaches_consensus_in_fewer_games():
    """N = 100, 120 seeds each: the median games to consensus falls by more than 20 %
    with exponent 2. Power, checked on 30 disjoint blocks of 120 seeds: the ratio of
    medians was 0.70 to 0.77 (mean 0.735, sd 0.018, so 0.8 is 3.6 sd away) and the
    Mann-Whitney p below 1e-16 in every block. The uniform choice gives a ratio of exactly
    1 on these seeds (same pairs, same draws), a weight inverted to 1 / count about 3.4."""
    n, seeds = 100, range(120)
    plain = np.array([well_mixed_games(n, s) for s in seeds])
    biased = np.array([well_mixed_games(n, s, speaker_choice="frequency",
                                        speaker_exponent=2.0) for s in seeds])
    assert np.median(biased) < 0.8 * np.median(plain), (np.median(biased), np.median(plain))
    assert stats.mannwhitneyu(biased, plain, alternative="less").pvalue < 1e-4
