"""Named random streams of one run (docs/model.md §11).

Every stream is a child of the run's ``numpy.random.SeedSequence``, addressed by a fixed
name (and robot), so adding a stream or drawing more from one never shifts another: the
same seed gives the same robot walks whatever the game or the interaction probabilities
(common random numbers across conditions).
"""

from __future__ import annotations

import math

import numpy as np

# the position in this tuple is the stream's spawn key: never reorder, only append
STREAM_NAMES = ("placement", "walk", "target", "decision", "speaking", "game", "avoidance",
                "visit_point")
_BLOCK = 256


def generator(seed: int, *key: int) -> np.random.Generator:
    """The generator of spawn key ``key`` under ``seed``."""
    return np.random.Generator(np.random.PCG64(np.random.SeedSequence(seed, spawn_key=key)))


class Uniforms:
    """Scalar U[0, 1) draws from a generator, fetched in blocks (a scalar numpy draw
    costs about a microsecond; a list pop a tenth of that)."""

    __slots__ = ("rng", "_buf", "_i")

    def __init__(self, rng: np.random.Generator) -> None:
        self.rng = rng
        self._buf: list[float] = []
        self._i = 0

    def next(self) -> float:
        i = self._i
        if i == len(self._buf):
            self._buf = self.rng.random(_BLOCK).tolist()
            i = 0
        self._i = i + 1
        return self._buf[i]

    def index(self, n: int) -> int:
        """A uniform integer in [0, n)."""
        return min(int(self.next() * n), n - 1)

    def steps(self, p: float) -> float:
        """Control steps until a per-step event of probability ``p``: Geometric(p), k >= 1.

        ``inf`` when ``p == 0`` (never). Drawn by inversion, ``k = ceil(log(U) / log(1-p))``.
        """
        if p <= 0.0:
            return math.inf
        if p >= 1.0:
            return 1
        u = 1.0 - self.next()  # in (0, 1]
        return max(1, math.ceil(math.log(u) / math.log1p(-p)))


class DiscPoints:
    """Points uniform in the unit disc, drawn in blocks (visit targets, docs/model.md §4)."""

    __slots__ = ("rng", "_buf", "_i")

    def __init__(self, rng: np.random.Generator) -> None:
        self.rng = rng
        self._buf: list[tuple[float, float]] = []
        self._i = 0

    def next(self) -> tuple[float, float]:
        i = self._i
        if i == len(self._buf):
            u = self.rng.random((2, _BLOCK))
            radius = np.sqrt(u[0])
            angle = np.pi * (2.0 * u[1] - 1.0)
            self._buf = list(zip((radius * np.cos(angle)).tolist(),
                                 (radius * np.sin(angle)).tolist(), strict=True))
            i = 0
        self._i = i + 1
        return self._buf[i]


class Streams:
    """The run's random streams: per-robot walk, target, visit-point and decision
    streams, and swarm-level placement, speaking, game and avoidance streams."""

    def __init__(self, seed: int, n_robots: int) -> None:
        self.seed = seed
        key = {name: i for i, name in enumerate(STREAM_NAMES)}
        self.placement = generator(seed, key["placement"])
        self.walk = [generator(seed, key["walk"], r) for r in range(n_robots)]
        self.target = [Uniforms(generator(seed, key["target"], r)) for r in range(n_robots)]
        self.decision = [Uniforms(generator(seed, key["decision"], r)) for r in range(n_robots)]
        self.visit_point = [DiscPoints(generator(seed, key["visit_point"], r))
                            for r in range(n_robots)]
        self.speaking = generator(seed, key["speaking"])
        self.game = generator(seed, key["game"])
        self.avoidance = generator(seed, key["avoidance"])
