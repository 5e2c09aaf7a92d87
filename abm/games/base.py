"""The language-game interface the engine calls (docs/model.md §5 to §9).

The engine knows nothing of words: it tells a game that a robot entered a source, asks
it what each speaker broadcasts, hands each hearer its one chosen message, and asks
whether the run has converged. A game knows nothing of SimPy: it sees the run's context
(configuration, its own random stream, the arena), the swarm through a read-only view
(commitment states, poses at the current instant), the history of commitment changes,
and the run's control, to which it may announce convergence. A game is a class
registered once in ``abm.registry.GAMES`` (docs/extending.md).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from abm.context import CommitmentHistory, RunContext, RunControl, SwarmView
from abm.motion import SOURCE_NAMES
from abm.registry import GAMES
from abm.swarm import STATE_NAMES

SOURCES = ("", *SOURCE_NAMES)  # source codes as the tables spell them


def nearest_source(arena, u, x: float, y: float) -> int:
    """The present source nearest (x, y); exact ties broken uniformly with a draw of ``u``
    (a fair coin between two)."""
    tied = arena.nearest_sources(x, y)
    return tied[0] if len(tied) == 1 else tied[u.index(len(tied))]


def words_table(rows: list[tuple]) -> dict[str, Any]:
    """The ``words`` table from rows (word, t_created, creator, source code, creator state
    code, how, tiebreak): every game that invents words records them alike."""
    cols = list(zip(*rows, strict=True)) if rows else [()] * 7
    return {
        "word": np.asarray(cols[0], dtype=np.int64),
        "t_created": np.asarray(cols[1], dtype=float),
        "creator": np.asarray(cols[2], dtype=np.int32),
        "source": [SOURCES[s] for s in cols[3]],
        "creator_state": [STATE_NAMES[s] for s in cols[4]],
        "how": list(cols[5]),
        "tiebreak": np.asarray(cols[6], dtype=float),
    }


@GAMES.register("none")
class LanguageGame:
    """Base class, and the ``none`` game: foraging only, nothing spoken."""

    name = "none"
    kind = "none"                 # the runs table's game_kind: none | naming | category
    wants_source_entries = False  # call on_source_entry at every source entry
    speaks = False                # the engine runs the speaking process
    supports_quorum = False       # accepts option quorum < 1 (docs/model.md §15.2)

    def __init__(self, ctx: RunContext, swarm: SwarmView, history: CommitmentHistory,
                 control: RunControl) -> None:
        self.ctx = ctx
        self.config = ctx.config
        self.arena = ctx.arena
        self.swarm = swarm
        self.history = history
        self.control = control

    def watches_entry(self, robot: int, source: int, x: float, y: float) -> bool:
        """Whether ``robot`` entering ``source`` at the predicted point ``(x, y)`` may
        matter. Asked when the trip is planned, so an entry that cannot change anything
        costs no event: a game answers False only if nothing until the entry can make it
        matter."""
        return self.wants_source_entries

    def watches_entries(self, robot: int, source: int, entries: np.ndarray) -> list[bool]:
        """``watches_entry`` of each row ``(t, x, y)`` of ``entries``, False where ``t``
        is inf (no entry): the entries of one plan, asked at once."""
        return [t < math.inf and self.watches_entry(robot, source, x, y)
                for t, x, y in entries.tolist()]

    def on_source_entry(self, robot: int, t: float, source: int, x: float, y: float) -> None:
        """Robot ``robot`` crossed into ``source`` at ``(x, y)`` at time ``t``."""

    def on_sources_changed(self, t: float) -> None:
        """A source appeared, moved or vanished at ``t`` (``self.arena`` shows the new
        arena; docs/model.md §16.3)."""

    def on_robot_failure(self, robot: int, t: float) -> None:
        """Robot ``robot`` stopped for good at ``t``: it plays no more (docs/model.md §16.4)."""

    # speaking (called by abm.speaking when ``speaks``): one control step at a time
    def begin_step(self, t: float) -> None:
        """A control step with at least one speaker starts."""

    def message(self, speaker: int, t: float) -> object | None:
        """What ``speaker`` broadcasts now (None: it stays silent)."""
        return None

    def hear(self, hearer: int, message: object, speaker: int, t: float) -> tuple[int, str]:
        """``hearer`` plays its one chosen message; returns (word, outcome) for the log."""
        raise NotImplementedError

    def hear_each(self, hearers: list[int], messages: list[object], speakers: list[int],
                  t: float) -> list[tuple[int, str]]:
        """``hear`` of each hearer in turn, its message and speaker at the same place."""
        hear = self.hear
        return [hear(h, m, s, t) for h, m, s in zip(hearers, messages, speakers, strict=True)]

    def end_step(self, t: float) -> None:
        """Every hearer of the step has resolved."""

    plays_lone_steps = False  # the engine may hand steps of one speaker to ``lone_steps``

    def lone_steps(self, times: np.ndarray, who: np.ndarray, receptions: np.ndarray,
                   k: int, spoke: np.ndarray, words: np.ndarray,
                   outcomes: np.ndarray) -> int:
        """Control steps of one speaker each, from step ``k`` on, played at once (a game
        whose ``begin_step`` does nothing, with ``plays_lone_steps``): ``who[j]`` speaks
        at ``times[j]``, heard by ``receptions[0, j]`` robots, the next ones of
        ``receptions[1]`` in that order; each step as ``message``, ``hear`` of each hearer
        and ``end_step`` would play it. Sets whether the speaker spoke (``spoke[j]``) and
        each game's word and outcome (a code into ``outcome_names``). Returns the step
        after the last played: the end, or the step after the first at whose end the
        language converged (the caller announces convergence, as after every step)."""
        raise NotImplementedError

    outcome_names: tuple[str, ...] = ()  # the outcomes ``lone_steps`` sets, by code

    @property
    def converged(self) -> bool:
        """Whether the run's language has converged (docs/model.md §7, §9)."""
        return False

    def snapshot(self, t: float) -> dict[str, Any]:
        """Observables for the snapshots table at time ``t``."""
        return {}

    def summary(self) -> dict[str, Any]:
        """Columns of the runs table at the end of the run."""
        return {}

    def tables(self) -> dict[str, dict[str, Any]]:
        """Extra tables (name -> columns) at the end of the run."""
        return {}
