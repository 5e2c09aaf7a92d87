"""The spatial category game (docs/model.md §9) on constructed scenes, and a converging run."""

from __future__ import annotations

import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from abm.config import default_config
from abm.geometry import enclosing_disc
from abm.motion import SOURCE_A, SOURCE_B
from abm.simulation import run
from tests.scenes import scene

T = 500.0
R0 = 0.3
A_X, B_X = -2.5, 2.5


def game_scene(states, positions=None, **config):
    positions = positions or [(0.0, 0.0)] * len(states)
    sim = scene(positions, states=states, game="category", r0=R0, p_sigma=0.0, **config)
    return sim, sim.game


def give(game, robot, x, y, words, r=R0):
    """A category of ``robot`` centred at (x, y) holding ``words``."""
    cat = game._create(robot, 0.0, x, y, set(words), "created")
    if r != R0:
        game._count(cat, -1)
        cat.set_disc((cat.x, cat.y, r))
        game._count(cat, +1)
    return cat


def test_a_hearer_with_no_matching_category_creates_one_there():
    sim, g = game_scene([1, 1])
    give(g, 1, 2.0, 0.0, [7])  # far from the received centre
    word, outcome = g.hear(1, (5, A_X + 0.1, 0.0, R0), 0, T)
    assert (word, outcome) == (5, "created")
    new = g.cats[1][-1]
    assert (new.x, new.y, new.r, new.words, new.source) == (A_X + 0.1, 0.0, R0, {5}, SOURCE_A)


def test_one_matching_category_plays_the_naming_game_on_its_inventory():
    sim, g = game_scene([1, 1])
    cat = give(g, 1, A_X, 0.0, [3, 4])
    assert g.hear(1, (3, A_X + 0.1, 0.05, R0), 0, T) == (3, "success")
    assert cat.words == {3} and len(g.cats[1]) == 1
    assert g.hear(1, (9, A_X, 0.0, R0), 0, T) == (9, "failure")
    assert cat.words == {3, 9}


def test_several_matching_categories_merge_two_by_two_then_play():
    sim, g = game_scene([1, 1])
    c1 = give(g, 1, A_X - 0.1, 0.0, [1])
    c2 = give(g, 1, A_X + 0.1, 0.0, [2])
    c3 = give(g, 1, A_X, 0.15, [3])
    far = give(g, 1, B_X, 0.0, [4])
    expected = enclosing_disc(enclosing_disc(c1.disc, c2.disc), c3.disc)
    word, outcome = g.hear(1, (2, A_X, 0.05, R0), 0, T)
    assert (word, outcome) == (2, "merge_success")
    assert [c.id for c in g.cats[1]] == [c1.id, far.id]  # merged into the first, by id
    merged = g.cats[1][0]
    assert merged.disc == pytest.approx(expected)
    assert merged.words == {2}  # union {1, 2, 3}, then collapsed on the known word 2
    # a new category inside the merged one: hearing an unknown word there merges and adds
    give(g, 1, A_X + 0.05, 0.0, [8])
    assert g.hear(1, (6, A_X + 0.02, 0.0, R0), 0, T) == (6, "merge_failure")
    assert g.cats[1][0].words == {2, 6, 8} and len(g.cats[1]) == 2


def test_a_committed_speaker_speaks_only_of_its_own_source():
    sim, g = game_scene([1, 0])
    give(g, 0, B_X, 0.0, [1])
    assert g.message(0, T) is None  # committed to A, only a B category: silent
    give(g, 0, A_X, 0.0, [2])
    for _ in range(50):
        word, x, y, r = g.message(0, T)
        assert word == 2 and x == A_X and r == R0
    give(g, 1, B_X, 0.0, [3])
    give(g, 1, A_X, 0.0, [4])
    spoken = {g.message(1, T)[0] for _ in range(200)}  # uncommitted: any category
    assert spoken == {3, 4}


def test_source_entry_creates_a_category_only_at_uncovered_points_after_warmup():
    sim, g = game_scene([1])
    g.on_source_entry(0, 100.0, SOURCE_A, A_X + 0.3, 0.0)  # warm-up: nothing
    assert g.cats[0] == []
    g.on_source_entry(0, T, SOURCE_A, A_X + 0.3, 0.0)
    assert len(g.cats[0]) == 1 and g.cats[0][0].r == R0
    g.on_source_entry(0, T + 1, SOURCE_A, A_X + 0.3, 0.1)  # covered: nothing new
    assert len(g.cats[0]) == 1 and len(g.word_rows) == 1
    g.on_source_entry(0, T + 2, SOURCE_A, A_X - 0.3, 0.0)  # uncovered: a second one
    assert len(g.cats[0]) == 2 and len(g.word_rows) == 2
    assert g.watches_entry(0, SOURCE_A, A_X, 0.3)  # not covered yet
    assert not g.watches_entry(0, SOURCE_A, A_X + 0.3, 0.05)  # covered: no event needed


def test_convergence_needs_one_category_per_source_then_one_word_per_source():
    sim, g = game_scene([1, 2, 1])
    for r in range(3):
        give(g, r, A_X, 0.0, [1])
        give(g, r, B_X, 0.0, [2] if r else [2, 5])
    g.end_step(T)
    assert g.t_cat_conv == T and g.t_word_conv is None  # robot 0's B category has 2 words
    g.hear(0, (2, B_X, 0.0, R0), 1, T + 1)
    g.end_step(T + 1)
    assert g.t_word_conv == T + 1 and g.converged
    extra = give(g, 2, A_X + 0.25, 0.0, [1])  # a later extra category: times stay first
    g.end_step(T + 2)
    assert g.t_cat_conv == T and extra.source == SOURCE_A


def test_snapshot_counts_and_geometry():
    sim, g = game_scene([1, 2])
    give(g, 0, A_X + 0.1, 0.0, [1])
    give(g, 1, B_X, 0.2, [2, 3])
    give(g, 1, A_X, 0.0, [1])
    snap = g.snapshot(T)
    assert snap["n_words"] == 3
    assert snap["n_categories_mean"] == 1.5 and snap["n_categories_max"] == 2
    assert snap["position_error"] == pytest.approx((0.1 + 0.2 + 0.0) / 3)
    assert snap["radius_mean"] == pytest.approx(R0)


def test_a_small_swarm_converges_on_two_categories_and_two_words():
    cfg = default_config().replace(game="category", n_robots=20, p_sigma=0.0, p_s=0.002,
                                   r0=0.4, t_max=30000.0)
    result = run(cfg, 0)
    s = result.summary
    assert s["converged"] and s["t_cat_conv"] <= s["t_word_conv"] == s["t_end"]
    assert 0 < s["final_position_error"] < 0.3 and s["final_radius"] >= 0.4
    last = result.tables["snapshots"].to_pandas().iloc[-1]
    assert last.n_words == 2 and last.n_categories_mean == 2.0
    events = result.tables["categories"].to_pandas()
    assert {"created", "word_added", "collapsed"} <= set(events.event)
    games = result.tables["games"].to_pandas()
    dist = [math.hypot(r.speaker_x - r.hearer_x, r.speaker_y - r.hearer_y)
            for r in games.itertuples()]
    assert max(dist) < 0.2


@settings(max_examples=40, deadline=None)
@given(st.lists(st.tuples(st.integers(0, 2), st.integers(0, 5), st.floats(-3.0, 3.0),
                          st.floats(-0.6, 0.6)), min_size=1, max_size=60))
def test_incremental_counts_equal_a_recount_after_any_sequence_of_games(messages):
    """The game keeps its counts incrementally (for convergence at every instant); after
    any sequence of heard messages they equal a recount from the categories."""
    sim, g = game_scene([0, 1, 2])
    for hearer, word, x, y in messages:
        g.hear(hearer, (word, x, y, R0), (hearer + 1) % 3, T)
    cats = [c for robot in g.cats for c in robot]
    assert g.n_categories == len(cats)
    assert g.sum_radius == pytest.approx(sum(c.r for c in cats))
    assert g.multi == sum(len(c.words) > 1 for c in cats)
    for robot in range(3):
        for source in (SOURCE_A, SOURCE_B):
            assert g.per_source[robot, source] == sum(c.source == source for c in g.cats[robot])
    holders = {}
    for c in cats:
        for w in c.words:
            holders[w] = holders.get(w, 0) + 1
    assert dict(g.holders) == holders
    for source in (SOURCE_A, SOURCE_B):
        per = {}
        for c in cats:
            if c.source == source:
                for w in c.words:
                    per[w] = per.get(w, 0) + 1
        assert dict(g.source_words[source]) == per
    # every category is associated with the source nearest its centre
    for c in cats:
        assert c.source == (SOURCE_A if abs(c.x - A_X) < abs(c.x - B_X) else SOURCE_B) \
            or abs(c.x) < 1e-12


def test_the_overlap_variant_matches_categories_overlapping_the_speakers_disc():
    sim, g = game_scene([1, 1], category_match="overlap")
    near = give(g, 1, A_X + 0.5, 0.0, [1])  # 0.5 from the centre: overlaps a 0.3 disc
    give(g, 1, A_X + 0.7, 0.0, [2])  # 0.7 away: no overlap with radius 0.3 + 0.3
    assert g.hear(1, (1, A_X, 0.0, R0), 0, T) == (1, "success")
    assert near.words == {1} and len(g.cats[1]) == 2
    sim2, g2 = game_scene([1, 1])  # docs/model.md: the centre is not inside: a new category
    give(g2, 1, A_X + 0.5, 0.0, [1])
    assert g2.hear(1, (1, A_X, 0.0, R0), 0, T) == (1, "created")


def test_r0disc_matches_every_category_overlapping_the_disc_of_radius_r0_around_the_centre():
    """Option category_match: r0disc (docs/model.md §12.4), every case: no overlap, one,
    several (merged), tangency (no overlap), and the speaker's radius plays no part."""
    # none: the nearest category is just beyond r0 + r of the received centre
    sim, g = game_scene([1, 1], category_match="r0disc")
    give(g, 1, A_X + 2 * R0 + 0.01, 0.0, [7])
    assert g.hear(1, (5, A_X, 0.0, R0), 0, T) == (5, "created")
    # tangent discs (distance exactly r0 + r) do not overlap
    sim, g = game_scene([1, 1], category_match="r0disc")
    give(g, 1, A_X + 2 * R0, 0.0, [7])
    assert g.hear(1, (5, A_X, 0.0, R0), 0, T) == (5, "created")
    # one: a category whose disc does not contain the centre but overlaps the r0 disc
    sim, g = game_scene([1, 1], category_match="r0disc")
    near = give(g, 1, A_X + 0.5, 0.0, [7])
    assert g.hear(1, (7, A_X, 0.0, 0.01), 0, T) == (7, "success")  # tiny sent radius ignored
    assert near.words == {7} and len(g.cats[1]) == 1
    assert g.hear(1, (8, A_X, 0.0, 5.0), 0, T) == (8, "failure")  # huge one too
    assert near.words == {7, 8} and len(g.cats[1]) == 1
    # several: both overlapping categories merge, the far one stays
    sim, g = game_scene([1, 1], category_match="r0disc")
    c1 = give(g, 1, A_X - 0.5, 0.0, [1])
    c2 = give(g, 1, A_X + 0.5, 0.0, [2])
    far = give(g, 1, A_X, 1.0, [3])  # 1.0 > r0 + r = 0.6 away
    expected = enclosing_disc(c1.disc, c2.disc)
    assert g.hear(1, (2, A_X, 0.0, R0), 0, T) == (2, "merge_success")
    merged = [c for c in g.cats[1] if c is not far]
    assert len(merged) == 1 and merged[0].disc == pytest.approx(expected)
    assert merged[0].words == {2} and far.words == {3}
    # under the literal rule (centre) none of these would match
    sim, g = game_scene([1, 1])
    give(g, 1, A_X + 0.5, 0.0, [7])
    assert g.hear(1, (7, A_X, 0.0, R0), 0, T) == (7, "created")


@pytest.mark.parametrize("opts, seed, cut", [
    (dict(r0=0.2, p_s=0.002, t_max=3000.0), 2, False),  # never converges: to t_max
    (dict(r0=0.4, p_sigma=0.0, p_s=0.02, t_max=8000.0), 3, True),  # converges in a batch
    (dict(r0=0.5, p_sigma=0.0, p_s=0.01, t_max=8000.0), 4, True),
    (dict(r0=0.4, p_sigma=0.0, p_s=0.01, t_max=2000.0, stop_at_convergence=False), 4, False),
    (dict(category_match="overlap", p_s=0.01, t_max=2000.0), 1, True),
    (dict(category_match="r0disc", p_s=0.01, t_max=2000.0), 1, True),
])
def test_steps_played_at_once_equal_the_steps_played_one_by_one_in_python(opts, seed, cut):
    """The one-speaker steps before the next event played at once (``Speaking._lone_loop``
    and ``_lone_batch``: ``compiled.category_lone_steps`` for the games, up to those that
    create or merge categories, and ``compiled.lone_games_log``) against every step by
    ``Speaking.step``, every game by ``CategoryGame.hear`` in Python: the same tables,
    event count and steps, whether or not convergence stops the run in a batch."""
    import pyarrow.compute as pc

    from abm.games.base import LanguageGame
    from abm.games.category import CategoryGame
    from abm.simulation import Simulation, result_of
    from abm.speaking import Speaking

    cfg = default_config().replace(game="category", **opts)
    runs, batches = [], []
    for at_once in (True, False):
        with pytest.MonkeyPatch.context() as patch:
            if at_once:  # each batch's steps and the steps it left (stopped in it)
                take = Speaking._lone_batch

                def recorded(self, t_arr, who, take=take):
                    k = take(self, t_arr, who)
                    batches.append((len(t_arr), len(t_arr) - k))
                    return k

                patch.setattr(Speaking, "_lone_batch", recorded)
            else:
                patch.setattr(Speaking, "BATCH", False)
                patch.setattr(CategoryGame, "hear_each", LanguageGame.hear_each)
            sim = Simulation(cfg, seed)
            sim.run()
        runs.append((result_of(sim), sim))
    (fast, together), (slow, alone) = runs
    assert together.speaking.lone and not alone.speaking.lone
    assert sum(n for n, _ in batches) > 0.5 * together.speaking.n_steps
    assert sum(n for n, _ in batches) > 1.5 * len(batches)  # several steps a batch
    assert any(left for _, left in batches) == cut
    assert ((together.speaking.n_steps, together.speaking.inline_steps)
            == (alone.speaking.n_steps, alone.speaking.inline_steps))
    assert fast.summary["n_events"] == slow.summary["n_events"]
    assert fast.summary["converged"] == (cut or "stop_at_convergence" in opts)
    for name, table in fast.tables.items():
        if name != "runs":
            assert table.equals(slow.tables[name]), name
    outcomes = set(fast.tables["games"].column("outcome").to_pylist())
    assert {"success", "failure", "created"} <= outcomes
    # the compiled games grew the arrays they write to: the table, and a category's words
    # where one held more than the 4 there is room for at first
    g = together.game
    most = pc.max(fast.tables["categories"].column("n_words")).as_py()
    assert len(g.a.log_f) > 256 and (g.a.words.shape[1] > 4) == (most > 4)
    assert most > 4 or seed != 2


@settings(max_examples=40, deadline=None)
@given(st.lists(st.tuples(st.integers(0, 2), st.integers(0, 5), st.floats(-3.0, 3.0),
                          st.floats(-0.6, 0.6)), min_size=1, max_size=60),
       st.sampled_from(["centre", "overlap", "r0disc"]))
def test_games_heard_at_once_equal_the_games_heard_one_by_one(messages, match):
    """``CategoryGame.hear_each`` (``compiled.category_hear_each`` up to the games that
    create or merge categories) against ``hear`` of each in turn, on twin games: the same
    outcomes, categories, counts and table."""
    once, alone = (game_scene([0, 1, 2], category_match=match)[1] for _ in range(2))
    for g in (once, alone):  # some words in categories first, so that games are played
        for robot in range(3):
            give(g, robot, A_X, 0.0, [robot, 3])
    hearers = [h for h, _, _, _ in messages]
    said = [(w, x, y, R0 * (1 + h)) for h, w, x, y in messages]
    speakers = [(h + 1) % 3 for h in hearers]
    assert once.hear_each(hearers, said, speakers, T) == [
        alone.hear(h, m, s, T) for h, m, s in zip(hearers, said, speakers, strict=True)]
    assert [[(c.id, c.disc, c.words, c.source) for c in cats] for cats in once.cats] == [
        [(c.id, c.disc, c.words, c.source) for c in cats] for cats in alone.cats]
    assert (once.holders, once.source_words, once.multi, once.ok_robots, once.events) == (
        alone.holders, alone.source_words, alone.multi, alone.ok_robots, alone.events)
    assert (once.n_categories, once.sum_radius, once.sum_error) == (
        alone.n_categories, alone.sum_radius, alone.sum_error)
