"""The minimal naming game, classic and spatial (docs/model.md §5 to §7).

Each robot holds an inventory of words (unique integers of the run). A speaker broadcasts
a word drawn uniformly from its inventory; a hearer that knows the received word
collapses its inventory to it (success), otherwise adds it (failure). Only hearers
update. Words are created by a speaker with an empty inventory (``classic``) or by a
robot with an empty inventory entering a source (``spatial``); each word is associated
with the source nearest its creator.

Holder counts are kept per word, so extinctions, the vocabulary size and convergence are
known at every instant without scanning inventories.

Two options go beyond the paper (docs/model.md §15): ``speaker_choice: frequency`` (a
speaker favours the words it has met most, ``abm.games.frequency.WordCounts``) and
``quorum`` (a robot whose last games as hearer were nearly all one word ignores unknown
words and creates none, ``abm.games.frequency.QuorumWindow``). At their defaults neither
memory exists and the game is the paper's, draw for draw.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from abm import compiled
from abm.context import CommitmentHistory, RunContext, RunControl, SwarmView
from abm.games.base import LanguageGame, nearest_source, words_table
from abm.games.classification import classify
from abm.games.frequency import QuorumWindow, WordCounts
from abm.motion import SOURCE_A, SOURCE_B
from abm.registry import GAMES
from abm.streams import Uniforms
from abm.swarm import UNCOMMITTED

SUCCESS, FAILURE = "success", "failure"
IGNORED = "ignored"  # option quorum: an unknown word heard in quorum changes nothing


class NamingGame(LanguageGame):
    """State and rules shared by both variants; subclasses say when words are created."""

    kind = "naming"
    speaks = True
    supports_quorum = True

    def __init__(self, ctx: RunContext, swarm: SwarmView, history: CommitmentHistory,
                 control: RunControl) -> None:
        super().__init__(ctx, swarm, history, control)
        n = ctx.config.n_robots
        self.u = Uniforms(ctx.streams.game)
        self.inventory: list[set[int]] = [set() for _ in range(n)]
        # per word
        self.word_source: list[int] = []
        self.holders: list[int] = []
        self.words: list[tuple] = []       # (word, t, creator, source, creator_state, how, key)
        # per robot and source: how many words of that source it holds
        n_sources = ctx.arena.n_sources
        self.words_of = np.zeros((n, n_sources + 1), dtype=np.int64)
        # (``snapshot``'s robots per state and per source of their words)
        self._census = (np.zeros(n_sources + 1, dtype=np.int64),
                        np.zeros(n_sources + 1, dtype=np.int64))
        self.alive = 0                     # distinct words present
        self.alive_by_source = [0] * (n_sources + 1)
        self.n_empty = n
        self.first_words: list[tuple] = []  # (robot, t, word, origin, state)
        self.word_events: list[tuple] = []  # (t, word, event, holders_before, vocab_size)
        self.t_converged: float | None = None
        # docs/model.md §15: word counts for frequency-biased speaking, the quorum window
        cfg = ctx.config
        self.counts = (WordCounts(n, cfg.speaker_exponent, cfg.frequency_decay)
                       if cfg.speaker_choice == "frequency" else None)
        self.quorum = QuorumWindow(n, cfg.quorum, cfg.quorum_window) if cfg.quorum < 1 else None

    def in_quorum(self, robot: int) -> bool:
        """Whether ``robot`` is in quorum (docs/model.md §15.2; never with quorum 1)."""
        return self.quorum is not None and self.quorum.in_quorum(robot)

    # ------------------------------------------------------------------ words
    def create_word(self, robot: int, t: float, how: str, x: float, y: float) -> int:
        """A new word in ``robot``'s empty inventory, associated with the nearest source."""
        word = len(self.word_source)
        source = nearest_source(self.arena, self.u, x, y)
        self.word_source.append(source)
        self.holders.append(0)
        state = int(self.swarm.state[robot])
        self.words.append((word, t, robot, source, state, how, self.u.next()))
        self.alive += 1
        self.alive_by_source[source] += 1
        self.word_events.append((t, word, "created", 0, self.alive))
        self._add(robot, word, t, "Cr")
        return word

    def _add(self, robot: int, word: int, t: float, origin: str) -> None:
        inv = self.inventory[robot]
        if not inv:
            self.n_empty -= 1
            state = "Un" if self.swarm.state[robot] == UNCOMMITTED else "Co"
            self.first_words.append((robot, t, word, origin, state))
        inv.add(word)
        self.holders[word] += 1
        self.words_of[robot, self.word_source[word]] += 1
        if self.counts is not None:  # created or heard: a first count of 1
            self.counts.bump(robot, word, t)

    def _collapse(self, robot: int, word: int, t: float) -> None:
        inv = self.inventory[robot]
        for other in inv:
            if other == word:
                continue
            self.holders[other] -= 1
            self.words_of[robot, self.word_source[other]] -= 1
            if self.holders[other] == 0:
                self.alive -= 1
                self.alive_by_source[self.word_source[other]] -= 1
                self._step_losses.setdefault(other, 0)
                self.word_events.append((t, other, "extinct", None, self.alive))
            else:
                self._step_losses[other] = self._step_losses.get(other, 0) + 1
        inv.clear()
        inv.add(word)
        if self.counts is not None:  # the dropped words' counts are forgotten
            self.counts.keep_only(robot, word)

    # ------------------------------------------------------------------ the game
    def begin_step(self, t: float) -> None:
        """A speaking step starts: holders lost in it are counted for extinction ties."""
        self._step_losses: dict[int, int] = {}
        self._step_first_event = len(self.word_events)

    def message(self, speaker: int, t: float) -> int | None:
        inv = self.inventory[speaker]
        if not inv:
            return None
        counts = self.counts
        if len(inv) == 1:
            word = next(iter(inv))
        elif counts is None:  # docs/model.md §5.2: uniformly
            words = sorted(inv)
            word = words[self.u.index(len(words))]
        else:  # §15.1: in proportion to count ** speaker_exponent, one draw as above
            word = counts.choose(speaker, sorted(inv), self.u.next())
        if counts is not None:
            counts.bump(speaker, word, t)
        return word

    def hear(self, hearer: int, word: int, speaker: int, t: float) -> tuple[int, str]:
        inv = self.inventory[hearer]
        quorum = self.quorum
        if word in inv:
            if quorum is not None:
                quorum.heard(hearer, word)
            if len(inv) > 1:
                self._collapse(hearer, word, t)
            if self.counts is not None:
                self.counts.bump(hearer, word, t)
            return word, SUCCESS
        if quorum is not None:  # §15.2: the window before this game decides; then it grows
            ignore = quorum.ignores(hearer, word)
            quorum.heard(hearer, word)
            if ignore:
                return word, IGNORED
        self._add(hearer, word, t, "Re")
        return word, FAILURE

    def end_step(self, t: float) -> None:
        """Fill in, for words that went extinct in this step, their holders at its start."""
        events = self.word_events
        for i in range(self._step_first_event, len(events)):
            t_e, word, kind, _, size = events[i]
            if kind == "extinct":
                events[i] = (t_e, word, kind, 1 + self._step_losses.get(word, 0), size)
        if self.t_converged is None and self.alive == 1 and self.n_empty == 0:
            self.t_converged = t

    def on_robot_failure(self, robot: int, t: float) -> None:
        """A failed robot leaves the game: its words lose a holder (a word it alone held
        goes extinct), and convergence is about the working robots (docs/model.md §16.4)."""
        inv = self.inventory[robot]
        if not inv:
            self.n_empty -= 1
        for word in sorted(inv):
            self.holders[word] -= 1
            self.words_of[robot, self.word_source[word]] -= 1
            if self.holders[word] == 0:
                self.alive -= 1
                self.alive_by_source[self.word_source[word]] -= 1
                self.word_events.append((t, word, "extinct", 1, self.alive))
        inv.clear()
        if self.t_converged is None and self.alive == 1 and self.n_empty == 0:
            self.t_converged = t
            self.control.on_converged(t)

    @property
    def converged(self) -> bool:
        return self.t_converged is not None

    # ------------------------------------------------------------------ observables
    def snapshot(self, t: float) -> dict[str, Any]:
        """docs/model.md §6 at time ``t``: populations by vocabulary, polarisation, matching
        and completeness, over any number of sources (§16.1)."""
        w = self.alive_by_source
        counts, holders = self._census
        p_m, p_s = compiled.naming_census(self.words_of, self.swarm.state, UNCOMMITTED,
                                          counts, holders)
        counts, holders = counts.tolist(), holders.tolist()
        present = self.arena.sources()
        best = max(counts[s] for s in present) if present else 0
        leaders = [s for s in present if counts[s] == best]
        if len(leaders) != 1:
            matching = complete = None  # no selected source: O and X undefined
        else:
            w_o = w[leaders[0]]
            w_x = sum(w) - w_o
            matching = w_x == 0 and w_o > 0
            complete = all(w[s] == 1 for s in present)  # one word for every source present
        out = {
            "n_words": self.alive,
            "n_words_a": w[SOURCE_A],
            "n_words_b": w[SOURCE_B],
            "n_pwa": holders[SOURCE_A],
            "n_pwb": holders[SOURCE_B],
            "n_pw0": self.n_empty,
            "n_pm": p_m,
            "n_ps": p_s,
            "polarised": p_s == 0,
            "matching": matching,
            "complete": complete,
        }
        if len(w) > 3:  # more than two sources: words present per source
            out["n_words_by_source"] = w[1:]
        return out

    def summary(self) -> dict[str, Any]:
        """The runs-table columns of docs/model.md §7 (convergence, last two words, class)."""
        result = classify(
            word_events=self.word_events,
            word_source={w[0]: w[3] for w in self.words},
            word_key={w[0]: w[6] for w in self.words},
            commitments=[(e.t, e.old, e.new) for e in self.history.events],
            t_conv=self.t_converged,
            second_letter_at=self.config.second_letter_at,
            n_sources=self.arena.n_sources,
        )
        return {"n_words_created": len(self.words), **result.columns()}

    def tables(self) -> dict[str, dict[str, Any]]:
        first = list(zip(*self.first_words, strict=True)) if self.first_words else [()] * 5
        events = list(zip(*self.word_events, strict=True)) if self.word_events else [()] * 5
        return {
            "words": words_table(self.words),
            "first_words": {
                "robot": np.asarray(first[0], dtype=np.int32),
                "t": np.asarray(first[1], dtype=float),
                "word": np.asarray(first[2], dtype=np.int64),
                "origin": list(first[3]),
                "state": list(first[4]),
            },
            "word_events": {
                "seq": np.arange(len(self.word_events), dtype=np.int32),
                "t": np.asarray(events[0], dtype=float),
                "word": np.asarray(events[1], dtype=np.int64),
                "event": list(events[2]),
                "holders_before": [h for h in events[3]],
                "vocab_size": np.asarray(events[4], dtype=np.int32),
            },
        }


@GAMES.register("classic")
class ClassicGame(NamingGame):
    """Words are created by speakers with an empty inventory (docs/model.md §5)."""


    def message(self, speaker: int, t: float) -> int | None:
        if not self.inventory[speaker]:
            if self.in_quorum(speaker):  # §15.2: no new word in quorum (silent)
                return None
            x, y = self.swarm.pose(speaker, t)[:2]
            word = self.create_word(speaker, t, "speaking", x, y)
            if self.counts is not None:  # §15.1: created (1), then spoken (1)
                self.counts.bump(speaker, word, t)
            return word
        return super().message(speaker, t)


@GAMES.register("spatial")
class SpatialGame(NamingGame):
    """Words are created on source entry with an empty inventory; empty speakers are
    silent (docs/model.md §5)."""

    wants_source_entries = True

    def watches_entry(self, robot: int, source: int, x: float, y: float) -> bool:
        return not self.inventory[robot]  # an inventory never empties again

    def on_source_entry(self, robot: int, t: float, source: int, x: float, y: float) -> None:
        if (t > self.config.t_warmup and not self.inventory[robot]
                and not self.in_quorum(robot)):  # §15.2: no new word in quorum
            self.create_word(robot, t, "source_entry", x, y)
