"""The spatial category game (docs/model.md §9), a second language-game plug-in.

A category is a disc (prototype centre, radius) with an inventory of words, associated
with the source nearest its centre. A robot entering a source at a point none of its
categories covers creates one there (radius ``r0``, one new word). A speaker picks one of
its categories (a committed robot: one of those of its own source, else it is silent; an
uncommitted robot: any) and broadcasts a word of it with the prototype centre. The
hearer's categories containing that centre decide: none, it creates one there holding the
word; one, it plays the naming game on that category's inventory; several, it merges them
two by two (smallest disc enclosing both, union of the inventories), then plays. Option
``category_match`` (docs/model.md §12.4): ``overlap``, the speaker also sends its
category's radius and the hearer's categories overlapping that disc match; ``r0disc``,
the hearer's categories overlapping the disc of radius r0 around the received centre
match (the message stays word and centre; the radius travels only for ``overlap``).
Option ``speaker_choice: frequency`` (docs/model.md §15.1): the word is drawn from the
chosen category's inventory by the speaker's word counts instead of uniformly.

Counts are kept incrementally so that both convergences are known at every instant:
categories per robot and source, categories holding more than one word, and for each
source how many of its categories hold each word.
"""

from __future__ import annotations

import math
from collections import Counter
from typing import Any

import numpy as np

from abm.context import CommitmentHistory, RunContext, RunControl, SwarmView
from abm.games.base import SOURCES, LanguageGame, nearest_source, words_table
from abm.games.frequency import WordCounts
from abm.geometry import Disc, enclosing_disc
from abm.registry import GAMES
from abm.streams import Uniforms
from abm.swarm import UNCOMMITTED


class Category:
    """One robot's category: a disc, its words, its associated source."""

    __slots__ = ("id", "robot", "x", "y", "r", "reach2", "source", "words")

    def __init__(self, cid: int, robot: int, disc: Disc, source: int, words: set[int]) -> None:
        self.id, self.robot = cid, robot
        self.set_disc(disc)
        self.source = source
        self.words = words

    def set_disc(self, disc: Disc) -> None:
        """The category's disc, and the squared reach the tests of a point compare with."""
        self.x, self.y, self.r = disc
        self.reach2 = self.r * self.r + 1e-12

    def covers(self, x: float, y: float) -> bool:
        return (x - self.x) ** 2 + (y - self.y) ** 2 <= self.reach2

    @property
    def disc(self) -> Disc:
        return Disc(self.x, self.y, self.r)


@GAMES.register("category")
class CategoryGame(LanguageGame):
    """docs/model.md §9, with the counts and convergence times of Figs. catEvo and catBox."""

    kind = "category"
    speaks = True
    wants_source_entries = True

    def __init__(self, ctx: RunContext, swarm: SwarmView, history: CommitmentHistory,
                 control: RunControl) -> None:
        super().__init__(ctx, swarm, history, control)
        n = ctx.config.n_robots
        self.n = n
        self.r0 = ctx.config.r0
        self.match = ctx.config.category_match
        self.u = Uniforms(ctx.streams.game)
        self.cats: list[list[Category]] = [[] for _ in range(n)]
        self.next_category = 0
        self.word_rows: list[tuple] = []     # (word, t, creator, source, state, how, key)
        self.events: list[tuple] = []        # (t, robot, category, event, x, y, r, source, n)
        self.holders: Counter[int] = Counter()  # word -> categories holding it
        slots = ctx.arena.n_sources + 1
        self.per_source = np.zeros((n, slots), dtype=np.int64)  # categories per robot, source
        self.present = np.array(ctx.arena.sources())  # the sources convergence is about
        self.ok_robots = 0                   # robots with exactly one category per source
        self.multi = 0                       # categories with more than one word
        self.source_words = [Counter() for _ in range(slots)]  # source -> word -> categories
        self.t_cat_conv: float | None = None
        self.t_word_conv: float | None = None
        # running sums over all categories, for the snapshots (docs/model.md §9)
        self.n_categories = 0
        self.sum_radius = 0.0
        self.sum_error = 0.0
        self.centres = [tuple(c) for c in ctx.arena.centres.tolist()]
        # docs/model.md §15.1: each robot's counts of the words its categories hold
        cfg = ctx.config
        self.counts = (WordCounts(n, cfg.speaker_exponent, cfg.frequency_decay)
                       if cfg.speaker_choice == "frequency" else None)

    # ------------------------------------------------------------------ bookkeeping
    def _nearest_source(self, x: float, y: float) -> int:
        return nearest_source(self.arena, self.u, x, y)

    def _ok(self, robot: int) -> int:
        return int((self.per_source[robot, self.present] == 1).all())

    def _count(self, cat: Category, sign: int) -> None:
        """Add (+1) or remove (-1) a category from every count."""
        sx, sy = self.centres[cat.source]
        self.n_categories += sign
        self.sum_radius += sign * cat.r
        self.sum_error += sign * math.hypot(cat.x - sx, cat.y - sy)
        was_ok = self._ok(cat.robot)
        self.per_source[cat.robot, cat.source] += sign
        self.ok_robots += self._ok(cat.robot) - was_ok
        if len(cat.words) > 1:
            self.multi += sign
        words = self.source_words[cat.source]
        for w in cat.words:
            self.holders[w] += sign
            words[w] += sign
            if self.holders[w] == 0:
                del self.holders[w]
            if words[w] == 0:
                del words[w]

    def _log(self, t: float, cat: Category, event: str) -> None:
        self.events.append((t, cat.robot, cat.id, event, cat.x, cat.y, cat.r, cat.source,
                            len(cat.words)))

    def _create(self, robot: int, t: float, x: float, y: float, words: set[int],
                event: str, source: int | None = None) -> Category:
        if source is None:
            source = self._nearest_source(x, y)
        cat = Category(self.next_category, robot, Disc(x, y, self.r0), source, words)
        self.next_category += 1
        self.cats[robot].append(cat)
        self._count(cat, +1)
        self._log(t, cat, event)
        return cat

    def _new_word(self, robot: int, t: float, source: int) -> int:
        word = len(self.word_rows)
        self.word_rows.append((word, t, robot, source, int(self.swarm.state[robot]),
                               "source_entry", self.u.next()))
        return word

    def _merge(self, matches: list[Category], t: float) -> Category:
        """Merge categories two by two into the first (by creation order)."""
        matches.sort(key=lambda c: c.id)
        into = matches[0]
        self._count(into, -1)
        for other in matches[1:]:
            self._count(other, -1)
            into.set_disc(enclosing_disc(into.disc, other.disc))
            into.words = into.words | other.words
            self.cats[other.robot].remove(other)
            self._log(t, other, "absorbed")
        into.source = self._nearest_source(into.x, into.y)
        self._count(into, +1)
        self._log(t, into, "merged")
        return into

    def _set_words(self, cat: Category, words: set[int]) -> None:
        """Replace a category's inventory (its disc and source unchanged)."""
        source_words = self.source_words[cat.source]
        holders = self.holders
        self.multi += (len(words) > 1) - (len(cat.words) > 1)
        for w in cat.words - words:
            holders[w] -= 1
            source_words[w] -= 1
            if holders[w] == 0:
                del holders[w]
            if source_words[w] == 0:
                del source_words[w]
        for w in words - cat.words:
            holders[w] += 1
            source_words[w] += 1
        cat.words = words

    def _play(self, cat: Category, word: int, t: float) -> bool:
        """The naming game on one category's inventory; True on success."""
        if word in cat.words:
            if len(cat.words) > 1:
                dropped = cat.words - {word}
                self._set_words(cat, {word})
                self._log(t, cat, "collapsed")
                if self.counts is not None:  # §15.1: counts of words the robot lost
                    held = set().union(*(c.words for c in self.cats[cat.robot]))
                    self.counts.discard(cat.robot, dropped - held)
            return True
        self._set_words(cat, cat.words | {word})
        self._log(t, cat, "word_added")
        return False

    def _check_convergence(self, t: float) -> None:
        if self.ok_robots != self.n:
            return
        if self.t_cat_conv is None:
            self.t_cat_conv = t
        if (self.t_word_conv is None and self.multi == 0
                and all(len(self.source_words[s]) == 1 for s in self.present)):
            self.t_word_conv = t
            self.control.on_converged(t)

    # ------------------------------------------------------------------ the game
    def watches_entry(self, robot: int, source: int, x: float, y: float) -> bool:
        """An entry point already covered stays covered: a robot's categories only grow
        (a merge encloses both discs, nothing is ever removed otherwise)."""
        for c in self.cats[robot]:  # noqa: SIM110 (a loop: no generator on a hot path)
            if (x - c.x) ** 2 + (y - c.y) ** 2 <= c.reach2:
                return False
        return True

    def on_source_entry(self, robot: int, t: float, source: int, x: float, y: float) -> None:
        if t <= self.config.t_warmup or any(c.covers(x, y) for c in self.cats[robot]):
            return
        category_source = self._nearest_source(x, y)
        word = self._new_word(robot, t, category_source)
        self._create(robot, t, x, y, {word}, "created", category_source)
        if self.counts is not None:  # §15.1: creating a word counts 1
            self.counts.bump(robot, word, t)
        self._check_convergence(t)

    def message(self, speaker: int, t: float) -> tuple[int, float, float, float] | None:
        cats = self.cats[speaker]
        if not cats:
            return None
        state = int(self.swarm.state[speaker])
        options = cats if state == UNCOMMITTED else [c for c in cats if c.source == state]
        if not options:
            return None
        cat = options[0] if len(options) == 1 else options[self.u.index(len(options))]
        words = sorted(cat.words)
        counts = self.counts
        if len(words) == 1:
            word = words[0]
        elif counts is None:  # docs/model.md §9.3: uniformly
            word = words[self.u.index(len(words))]
        else:  # §15.1: in proportion to count ** speaker_exponent, one draw as above
            word = counts.choose(speaker, words, self.u.next())
        if counts is not None:
            counts.bump(speaker, word, t)
        return word, cat.x, cat.y, cat.r

    def hear(self, hearer: int, message: tuple[int, float, float, float], speaker: int,
             t: float) -> tuple[int, str]:
        word, x, y, r = message
        if self.match == "overlap":  # the hearer's categories overlapping the speaker's disc
            matches = [c for c in self.cats[hearer]
                       if (x - c.x) ** 2 + (y - c.y) ** 2 < (r + c.r) ** 2]
        elif self.match == "r0disc":  # ... overlapping the disc of radius r0 around x
            r0 = self.r0
            matches = [c for c in self.cats[hearer]
                       if (x - c.x) ** 2 + (y - c.y) ** 2 < (r0 + c.r) ** 2]
        else:  # docs/model.md §9: categories containing the received prototype centre
            matches = [c for c in self.cats[hearer]
                       if (x - c.x) ** 2 + (y - c.y) ** 2 <= c.reach2]
        if self.counts is not None:  # §15.1: hearing a word in a played game counts 1
            self.counts.bump(hearer, word, t)
        if not matches:
            self._create(hearer, t, x, y, {word}, "created_heard")
            return word, "created"
        prefix = ""
        if len(matches) > 1:
            cat = self._merge(matches, t)
            prefix = "merge_"
        else:
            cat = matches[0]
        return word, prefix + ("success" if self._play(cat, word, t) else "failure")

    def end_step(self, t: float) -> None:
        self._check_convergence(t)

    def on_sources_changed(self, t: float) -> None:
        """Convergence is about the sources present now; errors about where they are."""
        self.present = np.array(self.arena.sources())
        self.centres = [tuple(c) for c in self.arena.centres.tolist()]
        cats = [c for robot in self.cats for c in robot]
        self.sum_error = sum(math.hypot(c.x - self.centres[c.source][0],
                                        c.y - self.centres[c.source][1]) for c in cats)
        self.ok_robots = sum(self._ok(r) for r in range(len(self.cats)) if self.swarm.working[r])
        self._check_convergence(t)

    def on_robot_failure(self, robot: int, t: float) -> None:
        """A failed robot's categories leave the counts; convergence is about the working
        robots (docs/model.md §16.4)."""
        for cat in list(self.cats[robot]):
            self._count(cat, -1)
            self._log(t, cat, "dropped")
        self.cats[robot] = []
        self.n -= 1
        self._check_convergence(t)

    @property
    def converged(self) -> bool:
        return self.t_word_conv is not None

    # ------------------------------------------------------------------ observables
    def _errors_and_radii(self) -> tuple[float | None, float | None]:
        """Mean position error |prototype - source centre| and mean radius."""
        if self.n_categories == 0:
            return None, None
        return self.sum_error / self.n_categories, self.sum_radius / self.n_categories

    def snapshot(self, t: float) -> dict[str, Any]:
        error, radius = self._errors_and_radii()
        return {
            "n_words": len(self.holders),
            # the running count is the sum of the robots' categories (np.mean's value)
            "n_categories_mean": self.n_categories / len(self.cats),
            "n_categories_max": max(map(len, self.cats)),
            "position_error": error,
            "radius_mean": radius,
        }

    def summary(self) -> dict[str, Any]:
        error, radius = self._errors_and_radii()
        return {
            "n_words_created": len(self.word_rows),
            "converged": self.t_word_conv is not None,
            "t_conv": self.t_word_conv,
            "t_cat_conv": self.t_cat_conv,
            "t_word_conv": self.t_word_conv,
            "final_position_error": error,
            "final_radius": radius,
        }

    def tables(self) -> dict[str, dict[str, Any]]:
        events = list(zip(*self.events, strict=True)) if self.events else [()] * 9
        return {
            "words": words_table(self.word_rows),
            "categories": {
                "t": np.asarray(events[0], dtype=float),
                "robot": np.asarray(events[1], dtype=np.int32),
                "category": np.asarray(events[2], dtype=np.int64),
                "event": list(events[3]),
                "x": np.asarray(events[4], dtype=float),
                "y": np.asarray(events[5], dtype=float),
                "radius": np.asarray(events[6], dtype=float),
                "source": [SOURCES[s] for s in events[7]],
                "n_words": np.asarray(events[8], dtype=np.int32),
            },
        }
