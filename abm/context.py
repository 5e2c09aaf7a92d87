"""What one run's parts share, and the narrow protocols through which they talk.

A component says in its constructor what it reads and what it emits: the frozen
``RunContext`` (configuration, control-step clock, random streams, arena), a
``SwarmView`` of positions and commitments, and event sinks for its records. Calls that
go back up the chain (the nest or collision avoidance asking the behaviour to re-plan a
robot, a game announcing convergence) go through the one-method protocols below, never
through the whole simulation. Nothing here imports SimPy.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, NamedTuple, Protocol

import numpy as np

if TYPE_CHECKING:
    from abm.config import Config
    from abm.motion import Arena
    from abm.streams import Streams


class StepClock:
    """The control-step grid ``n * tau_c``, in integer step indices (no drift)."""

    def __init__(self, tau: float) -> None:
        self.tau = tau

    def steps_after(self, t: float) -> int:
        """Index of the first step boundary strictly after ``t``."""
        return int(math.floor(t / self.tau + 1e-9)) + 1

    def time_of(self, n: int) -> float:
        return n * self.tau

    def event_time(self, t: float, k: float) -> float:
        """Time of the ``k``-th control-step boundary after ``t`` (inf for k = inf): where
        a per-step event drawn as a geometric number of steps ``k`` happens."""
        if not math.isfinite(k):
            return math.inf
        return self.time_of(self.steps_after(t) + int(k) - 1)


@dataclass(frozen=True)
class RunContext:
    """The run's fixed parts: configuration, seed, clock, random streams, arena."""

    config: Config
    seed: int
    clock: StepClock
    streams: Streams
    arena: Arena


# ---------------------------------------------------------------------------------------
# events (immutable records, flattened into tables at the end of the run)
# ---------------------------------------------------------------------------------------
class CommitmentEvent(NamedTuple):
    """A change of commitment (docs/model.md §4): states are 0 (U), 1 (A), 2 (B)."""

    t: float
    robot: int
    old: int
    new: int
    cause: str
    partner: int  # the sender of the message, -1 for none


class MessageRead(NamedTuple):
    """One nest message read (docs/model.md §4.7): every interaction edge of foraging."""

    t: float
    reader: int
    sender: int
    reader_state: int
    sender_state: int
    reader_in_nest: bool
    sender_in_nest: bool
    outcome: str  # recruited | inhibited | nothing


# ---------------------------------------------------------------------------------------
# why a robot re-plans outside its own decisions
# ---------------------------------------------------------------------------------------
@dataclass(frozen=True)
class CommitmentChanged:
    """Its commitment changed through a message it read at a control step in the nest."""


@dataclass(frozen=True)
class Avoid:
    """It must turn away from robot ``other`` (collision avoidance)."""

    other: int


@dataclass(frozen=True)
class SourcesChanged:
    """A source appeared, moved or vanished: plans made against the old arena are stale."""


@dataclass(frozen=True)
class Failed:
    """The robot stops for good."""


ReplanCause = CommitmentChanged | Avoid | SourcesChanged | Failed


# ---------------------------------------------------------------------------------------
# protocols
# ---------------------------------------------------------------------------------------
class SwarmView(Protocol):
    """Read access to the swarm: commitment states, which robots work, poses at an instant."""

    n: int
    state: np.ndarray
    working: np.ndarray
    all_robots: np.ndarray

    def positions(self, t: float, robots: np.ndarray | None = None
                  ) -> tuple[np.ndarray, np.ndarray]: ...

    def position(self, r: int, t: float) -> tuple[float, float]: ...

    def hearers(self, t: float, rows: np.ndarray, loc: np.ndarray, d2: float,
                listen: np.ndarray, speakers_hear: bool
                ) -> tuple[int, int, np.ndarray, np.ndarray]: ...

    def senders(self, t: float, rows: np.ndarray, reader: int, d2: float, nest_x: float,
                nest_y: float, r_nest2: float, anywhere: bool) -> tuple[np.ndarray, ...]: ...

    def near(self, t: float, x: np.ndarray, y: np.ndarray, radius: float) -> np.ndarray: ...

    def step_hearers(self, t: float, who: np.ndarray, radius: float, d2: float,
                     listen: np.ndarray, speakers_hear: bool
                     ) -> tuple[np.ndarray, np.ndarray, int, int, np.ndarray, np.ndarray]: ...

    def nest_senders(self, t: float, r: int, radius: float, d2: float, nest_x: float,
                     nest_y: float, r_nest2: float, anywhere: bool
                     ) -> tuple[np.ndarray, np.ndarray, np.ndarray]: ...

    def pose(self, r: int, t: float) -> tuple[float, float, float]: ...

    def counts(self) -> tuple[int, int, int]: ...


class CommitmentHistory(Protocol):
    """The commitment changes of the run so far, in time order."""

    events: list[CommitmentEvent]


class Replanner(Protocol):
    """Something outside a robot's own process changed what it must do."""

    def replan(self, robot: int, cause: ReplanCause) -> None: ...


class RunControl(Protocol):
    """The run's end: a game announces that its language converged."""

    def on_converged(self, t: float) -> None: ...
