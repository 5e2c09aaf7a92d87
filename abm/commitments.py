"""The robots' commitments (docs/model.md §4.1): the one writer of the swarm's states.

Every change goes through ``change``, which records a ``CommitmentEvent`` and tells the
listeners (the behaviour resets its per-state clocks; a change made outside a robot's own
decision, by the per-step nest scheme, also re-plans it). The record of changes is the
``CommitmentHistory`` that games and observers read.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from abm.context import CommitmentEvent

Listener = Callable[[CommitmentEvent, bool], None]


class Commitments:
    """Commitment states of the swarm and the history of their changes."""

    def __init__(self, state: np.ndarray) -> None:
        self.state = state
        self.events: list[CommitmentEvent] = []
        self._listeners: list[Listener] = []

    def subscribe(self, listener: Listener) -> None:
        """Call ``listener(event, replan)`` after every change."""
        self._listeners.append(listener)

    def change(self, robot: int, new: int, t: float, cause: str, partner: int = -1,
               replan: bool = False) -> None:
        """Robot ``robot`` becomes ``new`` at ``t``; ``replan`` when the change happens
        outside the robot's own decision, so that its current plan no longer holds."""
        event = CommitmentEvent(t, robot, int(self.state[robot]), new, cause, partner)
        self.state[robot] = new
        self.events.append(event)
        for listener in self._listeners:
            listener(event, replan)
