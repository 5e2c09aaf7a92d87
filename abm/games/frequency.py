"""Word-frequency estimates and quorum sensing for the language games (docs/model.md §15).

Two per-robot memories, both optional and both off by default:

* ``WordCounts`` (option ``speaker_choice: frequency``, docs/model.md §15.1): each robot
  keeps a count of every word of its inventory, raised by 1 when the robot creates the
  word, hears it in a played game and speaks it, and decaying as ``exp(-lambda dt)``
  (``frequency_decay`` = lambda, per second). A speaker draws a word of its inventory
  with probability proportional to ``count ** speaker_exponent``. The decay is applied
  lazily: a robot's counts are brought to the present only when one of them is raised
  (the decay is a factor common to all of a robot's counts, so it never changes the
  ratios a speaker draws from).
* ``QuorumWindow`` (option ``quorum``, docs/model.md §15.2): each robot remembers the
  words of its last ``quorum_window`` played games as hearer. It is *in quorum* when one
  word fills more than a share ``quorum`` of the whole window (count / window > q, so a
  robot that has heard fewer games than needed is never in quorum, and q = 1 is never
  exceeded: the option is off). In quorum it ignores unknown words other than that one.

Neither class draws random numbers: the game hands ``WordCounts.choose`` the uniform it
draws from its own stream, exactly where the uniform choice draws one.
"""

from __future__ import annotations

import math
from collections import Counter, deque
from collections.abc import Iterable, Sequence


def weighted_index(weights: Sequence[float], u: float) -> int:
    """The index ``i`` with ``sum(weights[:i]) <= u * total < sum(weights[:i + 1])`` for a
    uniform ``u`` in [0, 1): index ``i`` with probability ``weights[i] / total``. Zero
    weights are never chosen; when every weight is zero the choice is uniform."""
    total = math.fsum(weights)
    n = len(weights)
    if not total > 0.0:
        return min(int(u * n), n - 1)
    target = u * total
    acc = 0.0
    last = 0
    for i, w in enumerate(weights):
        if w > 0.0:
            acc += w
            last = i
            if target < acc:
                return i
    return last  # u * total rounded up to the total: the last positive weight


class WordCounts:
    """Each robot's decaying counts of the words of its inventory (docs/model.md §15.1)."""

    __slots__ = ("counts", "t_last", "decay", "exponent")

    def __init__(self, n_robots: int, exponent: float, decay: float) -> None:
        self.counts: list[dict[int, float]] = [{} for _ in range(n_robots)]
        self.t_last = [0.0] * n_robots
        self.exponent = exponent
        self.decay = decay  # lambda (1/s): counts are multiplied by exp(-lambda dt)

    def _age(self, robot: int, t: float) -> dict[int, float]:
        """The robot's counts brought to time ``t`` (the lazy decay)."""
        counts = self.counts[robot]
        dt = t - self.t_last[robot]
        if self.decay > 0.0 and dt > 0.0 and counts:
            factor = math.exp(-self.decay * dt)
            for w in counts:
                counts[w] *= factor
        if dt > 0.0:
            self.t_last[robot] = t
        return counts

    def bump(self, robot: int, word: int, t: float, amount: float = 1.0) -> None:
        """Raise ``robot``'s count of ``word`` by ``amount`` at time ``t``."""
        counts = self._age(robot, t)
        counts[word] = counts.get(word, 0.0) + amount

    def count(self, robot: int, word: int, t: float) -> float:
        """``robot``'s count of ``word`` at time ``t`` (0 for a word it has no count of)."""
        return self._age(robot, t).get(word, 0.0)

    def discard(self, robot: int, words: Iterable[int]) -> None:
        """Forget the counts of words that left the robot's inventory."""
        counts = self.counts[robot]
        for w in words:
            counts.pop(w, None)

    def keep_only(self, robot: int, word: int) -> None:
        """The inventory collapsed to ``word``: every other count is forgotten."""
        counts = self.counts[robot]
        kept = counts.get(word)
        counts.clear()
        if kept is not None:
            counts[word] = kept

    def weights(self, robot: int, words: Sequence[int]) -> list[float]:
        """``(count / max count) ** exponent`` for each word (the scale cancels; dividing
        by the largest keeps a large exponent from overflowing). All zero when no word
        has a count."""
        counts = self.counts[robot]
        raw = [counts.get(w, 0.0) for w in words]
        top = max(raw)
        if not top > 0.0:
            return [0.0] * len(words)
        a = self.exponent
        return [(c / top) ** a if c > 0.0 else (1.0 if a == 0.0 else 0.0) for c in raw]

    def choose(self, robot: int, words: Sequence[int], u: float) -> int:
        """The word a speaker says, for the uniform ``u``: ``words`` in a fixed order (the
        game sorts them), each with probability proportional to ``count ** exponent``;
        uniform when no word has a count."""
        return words[weighted_index(self.weights(robot, words), u)]


class QuorumWindow:
    """The words of each robot's last ``window`` games as hearer (docs/model.md §15.2)."""

    __slots__ = ("q", "window", "heard_words", "tally")

    def __init__(self, n_robots: int, q: float, window: int) -> None:
        self.q = q
        self.window = window
        self.heard_words: list[deque[int]] = [deque() for _ in range(n_robots)]
        self.tally: list[Counter[int]] = [Counter() for _ in range(n_robots)]

    def heard(self, robot: int, word: int) -> None:
        """``robot`` played a game as hearer with ``word``: it enters the window, and the
        oldest game leaves it once the window is full."""
        words, tally = self.heard_words[robot], self.tally[robot]
        words.append(word)
        tally[word] += 1
        if len(words) > self.window:
            old = words.popleft()
            tally[old] -= 1
            if tally[old] == 0:
                del tally[old]

    def share(self, robot: int, word: int) -> float:
        """``word``'s share of the robot's whole window (count / window)."""
        return self.tally[robot].get(word, 0) / self.window

    def quorum_words(self, robot: int) -> list[int]:
        """The words whose share of the robot's window exceeds ``q`` (at most one when
        q >= 1/2), in increasing order."""
        window, q = self.window, self.q
        return sorted(w for w, c in self.tally[robot].items() if c / window > q)

    def in_quorum(self, robot: int) -> bool:
        """Whether one word's share of the robot's window exceeds ``q``."""
        tally = self.tally[robot]
        return bool(tally) and max(tally.values()) / self.window > self.q

    def ignores(self, robot: int, word: int) -> bool:
        """Whether the robot, hearing ``word`` unknown to it, ignores it: it is in quorum
        and ``word`` is not one of its quorum words (the shared word itself is never
        ignored, else a robot could refuse the very convention it senses)."""
        window, q = self.window, self.q
        tally = self.tally[robot]
        if tally.get(word, 0) / window > q:
            return False
        return bool(tally) and max(tally.values()) / window > q
