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

The categories live in arrays (``CategoryArrays``), which this module's Python methods
and the compiled games of ``compiled.category_lone_steps`` change alike: the steps of one
speaker each that the engine takes together (``lone_steps``) are played there, up to a
game that creates or merges categories, which this module plays (its sums of distances
take Python's ``math.hypot``, which the C library's differs from in the last bit).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from abm import compiled
from abm.context import CommitmentHistory, RunContext, RunControl, SwarmView
from abm.games.base import SOURCES, LanguageGame, nearest_source, words_table
from abm.games.frequency import WordCounts
from abm.geometry import Disc, enclosing_disc
from abm.registry import GAMES
from abm.streams import AheadUniforms
from abm.swarm import UNCOMMITTED

# the categories table's events and the games' outcomes, by code (compiled.py's codes)
EVENTS = ("created", "created_heard", "absorbed", "merged", "word_added", "collapsed",
          "dropped")
_EVENT = {name: code for code, name in enumerate(EVENTS)}
OUTCOMES = ("success", "failure", "created", "merge_success", "merge_failure")
_OUTCOME = {name: code for code, name in enumerate(OUTCOMES)}
MATCHES = ("centre", "overlap", "r0disc")  # option category_match, by code
# the scalar counts (``CategoryArrays.counts``), by index
NEXT, OK_ROBOTS, MULTI, N_WORDS, N_WORKING, N_EVENTS = range(6)


class CategoryArrays:
    """Every robot's categories, in arrays a compiled loop can change: for category ``c``
    its disc (``disc[c]``: x, y, r and the squared reach a point is compared with), its
    robot, source and number of words (``info[c]``), its words in increasing order
    (``words[c]``); for each robot its categories in order (``of[r, :held[r]]``); for each
    word how many categories hold it (``holders``), and for each source (``per_word``)
    and how many words its categories hold (``source_words``); the scalar counts
    (``counts``, by the indices above); the categories table's rows (``log_f``: t, x, y,
    r; ``log_i``: robot, category, event, source, words). Each grows when full."""

    def __init__(self, n: int, slots: int) -> None:
        self.disc = np.zeros((64, 4))
        self.info = np.zeros((64, 3), dtype=np.int64)
        self.words = np.zeros((64, 4), dtype=np.int64)
        self.of = np.zeros((n, 4), dtype=np.int64)
        self.held = np.zeros(n, dtype=np.int64)
        self.holders = np.zeros(64, dtype=np.int64)
        self.per_word = np.zeros((slots, 64), dtype=np.int64)
        self.source_words = np.zeros(slots, dtype=np.int64)
        self.counts = np.zeros(6, dtype=np.int64)
        self.counts[N_WORKING] = n
        self.log_f = np.zeros((256, 4))
        self.log_i = np.zeros((256, 5), dtype=np.int64)
        self.conv = np.full(2, np.nan)  # t_cat_conv, t_word_conv (nan: not yet)

    @staticmethod
    def _grown(a: np.ndarray, size: int, axis: int = 0) -> np.ndarray:
        """``a`` with room for ``size`` along ``axis`` (doubled until it fits), zeros added."""
        have = a.shape[axis]
        if size <= have:
            return a
        while have < size:
            have *= 2
        shape = list(a.shape)
        shape[axis] = have
        out = np.zeros(shape, dtype=a.dtype)
        out[tuple(slice(0, k) for k in a.shape)] = a
        return out

    def room(self, categories: int = 0, per_robot: int = 0, words: int = 0,
             word_ids: int = 0, rows: int = 0) -> None:
        """Room for ``categories`` categories, ``per_robot`` per robot, ``words`` words in
        one category, word ids below ``word_ids``, ``rows`` rows of the table."""
        grown = self._grown
        self.disc = grown(self.disc, categories)
        self.info = grown(self.info, categories)
        self.words = grown(self.words, categories)
        self.words = grown(self.words, words, 1)
        self.of = grown(self.of, per_robot, 1)
        self.holders = grown(self.holders, word_ids)
        self.per_word = grown(self.per_word, word_ids, 1)
        self.log_f = grown(self.log_f, rows)
        self.log_i = grown(self.log_i, rows)


class Category:
    """One robot's category, read from (and its disc written to) the game's arrays."""

    __slots__ = ("a", "id")

    def __init__(self, arrays: CategoryArrays, cid: int) -> None:
        self.a, self.id = arrays, cid

    robot = property(lambda self: int(self.a.info[self.id, 0]))
    source = property(lambda self: int(self.a.info[self.id, 1]))
    x = property(lambda self: float(self.a.disc[self.id, 0]))
    y = property(lambda self: float(self.a.disc[self.id, 1]))
    r = property(lambda self: float(self.a.disc[self.id, 2]))
    reach2 = property(lambda self: float(self.a.disc[self.id, 3]))

    @property
    def words(self) -> set[int]:
        return set(self.a.words[self.id, :self.a.info[self.id, 2]].tolist())

    def set_disc(self, disc: Disc) -> None:
        """The category's disc, and the squared reach the tests of a point compare with."""
        x, y, r = disc
        self.a.disc[self.id] = (x, y, r, r * r + 1e-12)

    @property
    def disc(self) -> Disc:
        x, y, r, _ = self.a.disc[self.id].tolist()
        return Disc(x, y, r)


def _count_property(index: int, doc: str) -> property:
    def get(self) -> int:
        return int(self.a.counts[index])

    def put(self, value: int) -> None:
        self.a.counts[index] = value

    return property(get, put, doc=doc)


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
        self.n_robots = n
        self.r0 = ctx.config.r0
        self.match = ctx.config.category_match
        self.u = AheadUniforms(ctx.streams.game)
        slots = ctx.arena.n_sources + 1
        self.a = CategoryArrays(n, slots)
        self._views: dict[int, Category] = {}
        self.word_rows: list[tuple] = []     # (word, t, creator, source, state, how, key)
        self.per_source = np.zeros((n, slots), dtype=np.int64)  # categories per robot, source
        self.present = np.array(ctx.arena.sources())  # the sources convergence is about
        # running sums over all categories, for the snapshots (docs/model.md §9)
        self.n_categories = 0
        self.sum_radius = 0.0
        self.sum_error = 0.0
        self.centres = [tuple(c) for c in ctx.arena.centres.tolist()]
        # docs/model.md §15.1: each robot's counts of the words its categories hold
        cfg = ctx.config
        self.counts = (WordCounts(n, cfg.speaker_exponent, cfg.frequency_decay)
                       if cfg.speaker_choice == "frequency" else None)
        self._match = MATCHES.index(self.match)
        self._pos = np.zeros(4, dtype=np.int64)  # (``lone_steps``' place: step, game, ...)
        self._said = np.zeros(3)

    next_category = _count_property(NEXT, "Categories created so far (the next one's id).")
    ok_robots = _count_property(OK_ROBOTS, "Robots with exactly one category per source.")
    multi = _count_property(MULTI, "Categories with more than one word.")
    n = _count_property(N_WORKING, "Working robots (convergence is about them).")

    # ------------------------------------------------------------------ views
    def _view(self, cid: int) -> Category:
        view = self._views.get(cid)
        if view is None:
            view = self._views[cid] = Category(self.a, cid)
        return view

    @property
    def cats(self) -> list[list[Category]]:
        """Each robot's categories, in order."""
        a = self.a
        return [[self._view(c) for c in a.of[r, :a.held[r]].tolist()]
                for r in range(self.n_robots)]

    @property
    def holders(self) -> dict[int, int]:
        """Word -> categories holding it."""
        return {w: c for w, c in enumerate(self.a.holders.tolist()) if c}

    @property
    def source_words(self) -> list[dict[int, int]]:
        """Source -> word -> its categories holding it."""
        return [{w: c for w, c in enumerate(row) if c} for row in self.a.per_word.tolist()]

    @property
    def t_cat_conv(self) -> float | None:
        t = float(self.a.conv[0])
        return None if math.isnan(t) else t

    @property
    def t_word_conv(self) -> float | None:
        t = float(self.a.conv[1])
        return None if math.isnan(t) else t

    @property
    def events(self) -> list[tuple]:
        """The categories table's rows: (t, robot, category, event, x, y, r, source, n)."""
        a, n = self.a, int(self.a.counts[N_EVENTS])
        return [(t, robot, c, EVENTS[e], x, y, r, s, k)
                for (t, x, y, r), (robot, c, e, s, k)
                in zip(a.log_f[:n].tolist(), a.log_i[:n].tolist(), strict=True)]

    # ------------------------------------------------------------------ bookkeeping
    def _nearest_source(self, x: float, y: float) -> int:
        return nearest_source(self.arena, self.u, x, y)

    def _ok(self, robot: int) -> int:
        return int((self.per_source[robot, self.present] == 1).all())

    def _words(self, cid: int) -> list[int]:
        a = self.a
        return a.words[cid, :a.info[cid, 2]].tolist()

    def _tally(self, words: list[int], source: int, sign: int) -> None:
        """Add (+1) or remove (-1) one category's holding of ``words`` at ``source``."""
        a = self.a
        holders, per_word = a.holders, a.per_word[source]
        n_words, held = int(a.counts[N_WORDS]), int(a.source_words[source])
        for w in words:
            before = int(holders[w])
            holders[w] = before + sign
            n_words += (before == 0) - (before + sign == 0)
            before = int(per_word[w])
            per_word[w] = before + sign
            held += (before == 0) - (before + sign == 0)
        a.counts[N_WORDS], a.source_words[source] = n_words, held

    def _count(self, cat: Category | int, sign: int) -> None:
        """Add (+1) or remove (-1) a category from every count."""
        a = self.a
        cid = cat if isinstance(cat, int) else cat.id
        robot, source, n_words = a.info[cid].tolist()
        x, y, r, _ = a.disc[cid].tolist()
        sx, sy = self.centres[source]
        self.n_categories += sign
        self.sum_radius += sign * r
        self.sum_error += sign * math.hypot(x - sx, y - sy)
        was_ok = self._ok(robot)
        self.per_source[robot, source] += sign
        self.ok_robots += self._ok(robot) - was_ok
        if n_words > 1:
            self.multi += sign
        self._tally(self._words(cid), source, sign)

    def _log(self, t: float, cid: int, event: str) -> None:
        a = self.a
        k = int(a.counts[N_EVENTS])
        a.room(rows=k + 1)
        robot, source, n_words = a.info[cid].tolist()
        a.log_f[k] = (t, *a.disc[cid, :3].tolist())
        a.log_i[k] = (robot, cid, _EVENT[event], source, n_words)
        a.counts[N_EVENTS] = k + 1

    def _more_room(self) -> None:
        """Room for a word more in every category and a row more in the table (what a
        compiled game that returned LONE_ROOM needs)."""
        a = self.a
        a.room(words=int(a.info[:self.next_category, 2].max()) + 1,
               rows=int(a.counts[N_EVENTS]) + 1)

    def _put_words(self, cid: int, words: set[int]) -> None:
        """Write a category's inventory (no count changes)."""
        a = self.a
        a.room(words=len(words))
        a.words[cid, :len(words)] = sorted(words)
        a.info[cid, 2] = len(words)

    def _create(self, robot: int, t: float, x: float, y: float, words: set[int],
                event: str, source: int | None = None) -> Category:
        if source is None:
            source = self._nearest_source(x, y)
        a = self.a
        cid = self.next_category
        held = int(a.held[robot])
        a.room(categories=cid + 1, per_robot=held + 1, word_ids=max(words) + 1)
        a.info[cid] = (robot, source, 0)
        cat = self._view(cid)
        cat.set_disc(Disc(x, y, self.r0))
        self._put_words(cid, words)
        a.of[robot, held] = cid
        a.held[robot] = held + 1
        self.next_category = cid + 1
        self._count(cid, +1)
        self._log(t, cid, event)
        return cat

    def _new_word(self, robot: int, t: float, source: int) -> int:
        word = len(self.word_rows)
        self.word_rows.append((word, t, robot, source, int(self.swarm.state[robot]),
                               "source_entry", self.u.next()))
        self.a.room(word_ids=word + 1)
        return word

    def _remove(self, robot: int, cid: int) -> None:
        """Take category ``cid`` out of its robot's, keeping the order of the others."""
        a = self.a
        held = int(a.held[robot])
        row = a.of[robot, :held].tolist()
        row.remove(cid)
        a.of[robot, :held - 1] = row
        a.held[robot] = held - 1

    def _merge(self, matches: list[int], t: float) -> int:
        """Merge categories two by two into the first (by creation order)."""
        matches.sort()
        into = matches[0]
        cat = self._view(into)
        self._count(into, -1)
        for other in matches[1:]:
            self._count(other, -1)
            cat.set_disc(enclosing_disc(cat.disc, self._view(other).disc))
            self._put_words(into, set(self._words(into)) | set(self._words(other)))
            self._remove(int(self.a.info[other, 0]), other)
            self._log(t, other, "absorbed")
        self.a.info[into, 1] = self._nearest_source(cat.x, cat.y)
        self._count(into, +1)
        self._log(t, into, "merged")
        return into

    def _set_words(self, cid: int, words: set[int]) -> None:
        """Replace a category's inventory (its disc and source unchanged)."""
        old = set(self._words(cid))
        source = int(self.a.info[cid, 1])
        self.multi += (len(words) > 1) - (len(old) > 1)
        self._tally(sorted(old - words), source, -1)
        self._tally(sorted(words - old), source, +1)
        self._put_words(cid, words)

    def _play(self, cid: int, word: int, t: float) -> bool:
        """The naming game on one category's inventory; True on success."""
        words = set(self._words(cid))
        if word in words:
            if len(words) > 1:
                dropped = words - {word}
                self._set_words(cid, {word})
                self._log(t, cid, "collapsed")
                if self.counts is not None:  # §15.1: counts of words the robot lost
                    robot = int(self.a.info[cid, 0])
                    a = self.a
                    held = set().union(*(set(self._words(c))
                                         for c in a.of[robot, :a.held[robot]].tolist()))
                    self.counts.discard(robot, dropped - held)
            return True
        self._set_words(cid, words | {word})
        self._log(t, cid, "word_added")
        return False

    def _check_convergence(self, t: float) -> None:
        a = self.a
        if self.ok_robots != self.n:
            return
        if math.isnan(a.conv[0]):
            a.conv[0] = t
        if (math.isnan(a.conv[1]) and self.multi == 0
                and (a.source_words[self.present] == 1).all()):
            a.conv[1] = t
            self.control.on_converged(t)

    # ------------------------------------------------------------------ the game
    def watches_entry(self, robot: int, source: int, x: float, y: float) -> bool:
        """An entry point already covered stays covered: a robot's categories only grow
        (a merge encloses both discs, nothing is ever removed otherwise)."""
        a = self.a
        return not compiled.category_covers(a.disc, a.of, a.held, robot, x, y)

    def watches_entries(self, robot: int, source: int, entries: np.ndarray) -> list[bool]:
        a = self.a
        return compiled.category_watches(a.disc, a.of, a.held, robot, entries).tolist()

    def on_source_entry(self, robot: int, t: float, source: int, x: float, y: float) -> None:
        a = self.a
        if t <= self.config.t_warmup or compiled.category_covers(a.disc, a.of, a.held,
                                                                 robot, x, y):
            return
        category_source = self._nearest_source(x, y)
        word = self._new_word(robot, t, category_source)
        self._create(robot, t, x, y, {word}, "created", category_source)
        if self.counts is not None:  # §15.1: creating a word counts 1
            self.counts.bump(robot, word, t)
        self._check_convergence(t)

    def message(self, speaker: int, t: float) -> tuple[int, float, float, float] | None:
        a = self.a
        cats = a.of[speaker, :a.held[speaker]].tolist()
        if not cats:
            return None
        state = int(self.swarm.state[speaker])
        options = (cats if state == UNCOMMITTED
                   else [c for c in cats if a.info[c, 1] == state])
        if not options:
            return None
        cat = options[0] if len(options) == 1 else options[self.u.index(len(options))]
        words = self._words(cat)
        counts = self.counts
        if len(words) == 1:
            word = words[0]
        elif counts is None:  # docs/model.md §9.3: uniformly
            word = words[self.u.index(len(words))]
        else:  # §15.1: in proportion to count ** speaker_exponent, one draw as above
            word = counts.choose(speaker, words, self.u.next())
        if counts is not None:
            counts.bump(speaker, word, t)
        x, y, r, _ = a.disc[cat].tolist()
        return word, x, y, r

    def hear(self, hearer: int, message: tuple[int, float, float, float], speaker: int,
             t: float) -> tuple[int, str]:
        word, x, y, r = message
        a = self.a
        cats = a.of[hearer, :a.held[hearer]].tolist()
        discs = a.disc[cats].tolist()
        if self.match == "overlap":  # the hearer's categories overlapping the speaker's disc
            matches = [c for c, (cx, cy, cr, _) in zip(cats, discs, strict=True)
                       if (x - cx) ** 2 + (y - cy) ** 2 < (r + cr) ** 2]
        elif self.match == "r0disc":  # ... overlapping the disc of radius r0 around x
            r0 = self.r0
            matches = [c for c, (cx, cy, cr, _) in zip(cats, discs, strict=True)
                       if (x - cx) ** 2 + (y - cy) ** 2 < (r0 + cr) ** 2]
        else:  # docs/model.md §9: categories containing the received prototype centre
            matches = [c for c, (cx, cy, _, reach2) in zip(cats, discs, strict=True)
                       if (x - cx) ** 2 + (y - cy) ** 2 <= reach2]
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

    outcome_names = OUTCOMES

    @property
    def plays_lone_steps(self) -> bool:
        """Not under ``speaker_choice: frequency`` (its counts are Python's)."""
        return self.counts is None

    def lone_steps(self, times: np.ndarray, who: np.ndarray, receptions: np.ndarray,
                   k: int, spoke: np.ndarray, words: np.ndarray,
                   outcomes: np.ndarray) -> int:
        """``LanguageGame.lone_steps``, by ``compiled.category_lone_steps`` up to a game
        that creates or merges categories, which ``hear`` plays (then the compiled loop
        goes on), or a category or the table that needs more room."""
        a, u, pos, said = self.a, self.u, self._pos, self._said
        pos.fill(0)
        if k:
            pos[0], pos[1] = k, receptions[0, :k].sum()
        match = self._match
        while True:
            u.ahead(2 * (len(times) - int(pos[0])))  # (a message draws two at most)
            status = compiled.category_lone_steps(
                times, who, receptions, self.swarm.state, u.buf, u.state, a.disc, a.info,
                a.words, a.of, a.held, a.holders, a.per_word, a.source_words, a.counts,
                self.present, a.conv, a.log_f, a.log_i, match, self.r0, UNCOMMITTED, pos,
                said, spoke, words, outcomes)
            if status <= compiled.LONE_CONVERGED:  # (LONE_DONE or LONE_CONVERGED)
                return int(pos[0])
            j, i, _, word = pos.tolist()
            if status == compiled.LONE_ROOM:  # a category's words or the table is full
                self._more_room()
                continue
            # compiled.LONE_HEAR: a game that creates or merges categories
            x, y, r = said.tolist()
            word, outcome = self.hear(int(receptions[1, i]), (word, x, y, r), int(who[j]),
                                      float(times[j]))
            words[i], outcomes[i] = word, _OUTCOME[outcome]
            pos[1] = i + 1

    def hear_each(self, hearers: list[int], messages: list[tuple[int, float, float, float]],
                  speakers: list[int], t: float) -> list[tuple[int, str]]:
        """``hear`` of each in turn, by ``compiled.category_hear_each`` up to a game that
        creates or merges categories, which ``hear`` plays."""
        if self.counts is not None or len(hearers) < 2:
            return super().hear_each(hearers, messages, speakers, t)
        a, pos = self.a, self._pos
        said_words = np.array([m[0] for m in messages], dtype=np.int64)
        said = np.array([m[1:] for m in messages])
        codes = np.zeros(len(hearers), dtype=np.int64)
        who = np.array(hearers, dtype=np.int64)
        pos[0] = 0
        while True:
            status = compiled.category_hear_each(
                who, said_words, said, t, a.disc, a.info, a.words, a.of, a.held, a.holders,
                a.per_word, a.source_words, a.counts, a.log_f, a.log_i, self._match,
                self.r0, pos, codes)
            if status == compiled.LONE_DONE:
                break
            i = int(pos[0])
            if status == compiled.LONE_ROOM:
                self._more_room()
                continue
            codes[i] = _OUTCOME[self.hear(hearers[i], messages[i], speakers[i], t)[1]]
            pos[0] = i + 1
        return [(m[0], OUTCOMES[c]) for m, c in zip(messages, codes.tolist(), strict=True)]

    def end_step(self, t: float) -> None:
        self._check_convergence(t)

    def on_sources_changed(self, t: float) -> None:
        """Convergence is about the sources present now; errors about where they are."""
        self.present = np.array(self.arena.sources())
        self.centres = [tuple(c) for c in self.arena.centres.tolist()]
        cats = [c for robot in self.cats for c in robot]
        self.sum_error = sum(math.hypot(c.x - self.centres[c.source][0],
                                        c.y - self.centres[c.source][1]) for c in cats)
        self.ok_robots = sum(self._ok(r) for r in range(self.n_robots) if self.swarm.working[r])
        self._check_convergence(t)

    def on_robot_failure(self, robot: int, t: float) -> None:
        """A failed robot's categories leave the counts; convergence is about the working
        robots (docs/model.md §16.4)."""
        a = self.a
        for cid in a.of[robot, :a.held[robot]].tolist():
            self._count(cid, -1)
            self._log(t, cid, "dropped")
        a.held[robot] = 0
        self.n -= 1
        self._check_convergence(t)

    @property
    def converged(self) -> bool:
        return not math.isnan(self.a.conv[1])

    # ------------------------------------------------------------------ observables
    def _errors_and_radii(self) -> tuple[float | None, float | None]:
        """Mean position error |prototype - source centre| and mean radius."""
        if self.n_categories == 0:
            return None, None
        return self.sum_error / self.n_categories, self.sum_radius / self.n_categories

    def snapshot(self, t: float) -> dict[str, Any]:
        error, radius = self._errors_and_radii()
        return {
            "n_words": int(self.a.counts[N_WORDS]),
            # the running count is the sum of the robots' categories (np.mean's value)
            "n_categories_mean": self.n_categories / self.n_robots,
            "n_categories_max": int(self.a.held.max()),
            "position_error": error,
            "radius_mean": radius,
        }

    def summary(self) -> dict[str, Any]:
        error, radius = self._errors_and_radii()
        return {
            "n_words_created": len(self.word_rows),
            "converged": self.converged,
            "t_conv": self.t_word_conv,
            "t_cat_conv": self.t_cat_conv,
            "t_word_conv": self.t_word_conv,
            "final_position_error": error,
            "final_radius": radius,
        }

    def tables(self) -> dict[str, dict[str, Any]]:
        a, n = self.a, int(self.a.counts[N_EVENTS])
        log_f, log_i = a.log_f[:n], a.log_i[:n]
        return {
            "words": words_table(self.word_rows),
            "categories": {
                "t": log_f[:, 0].copy(),
                "robot": log_i[:, 0].astype(np.int32),
                "category": log_i[:, 1].copy(),
                "event": [EVENTS[e] for e in log_i[:, 2].tolist()],
                "x": log_f[:, 1].copy(),
                "y": log_f[:, 2].copy(),
                "radius": log_f[:, 3].copy(),
                "source": [SOURCES[s] for s in log_i[:, 3].tolist()],
                "n_words": log_i[:, 4].astype(np.int32),
            },
        }
