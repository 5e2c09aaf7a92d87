"""Named random streams of one run, one per purpose (docs/model.md §11).

Every stream is a child of the run's ``numpy.random.SeedSequence``, addressed by a fixed
name (and robot), so adding a stream or drawing more from one never shifts another: the
same seed gives the same robot walks whatever the game or the interaction probabilities
(common random numbers across conditions).
"""

from __future__ import annotations

import math

import numpy as np

from abm import compiled

# The position in this tuple is the stream's spawn key: never reorder, only append.
# Per robot: walk (turns and run lengths), target (a new trip's heading, depth draws),
# homing (the p_return clock; key 3 served every decision before the streams were split),
# visit_point (uniform points in an area), abandonment (the p_alpha clock), nest (whether
# a nest visit reads, whom it reads, and the response), avoidance (the manoeuvre's turn),
# dwell (the pauses of committed robots at their nest points, option nest_dwell_s),
# sensing (missed source entries, option area_detection_noise).
# Swarm-level: placement, speaking, game, failures (who fails when), loss (broadcasts lost).
STREAM_NAMES = ("placement", "walk", "target", "homing", "speaking", "game", "avoidance",
                "visit_point", "abandonment", "nest", "dwell", "failures", "sensing", "loss")
_BLOCK = 256


def generator(seed: int, *key: int) -> np.random.Generator:
    """The generator of spawn key ``key`` under ``seed``."""
    return np.random.Generator(np.random.PCG64(np.random.SeedSequence(seed, spawn_key=key)))


class _Buffered:
    """Scalar draws fetched in blocks (a scalar numpy draw costs about a microsecond; a
    list index a tenth of that). ``tell`` and ``seek`` move within the last two blocks, so
    that draws made ahead for a plan that was cut short can be given back (docs/model.md
    §11: a robot's motion then does not depend on how far ahead it planned)."""

    __slots__ = ("rng", "_buf", "_i", "_start")

    def __init__(self, rng: np.random.Generator) -> None:
        self.rng = rng
        self._buf: list = []
        self._i = 0
        self._start = 0  # absolute index of _buf[0]

    def _block(self) -> list:
        raise NotImplementedError

    def _take(self) -> int:
        """The buffer index of the next draw (refilled when used up), then moves on."""
        i = self._i
        if i == len(self._buf):
            self._refill()
            i = self._i
        self._i = i + 1
        return i

    def _refill(self) -> None:
        cut = max(len(self._buf) - _BLOCK, 0)  # keep the last block
        self._start += cut
        self._i -= cut
        self._extend(cut)

    def _extend(self, cut: int) -> None:
        """Drop the first ``cut`` draws of the buffer and append a new block."""
        self._buf = self._buf[cut:] + self._block()

    def tell(self) -> int:
        """The absolute position of the next draw."""
        return self._start + self._i

    def seek(self, position: int) -> None:
        """Make the draw at ``position`` (a recent ``tell``) the next one."""
        i = position - self._start
        if not 0 <= i <= len(self._buf):
            raise ValueError(f"cannot seek to draw {position}: only the last two blocks kept")
        self._i = i


class Uniforms(_Buffered):
    """Scalar U[0, 1) draws from a generator."""

    __slots__ = ()

    def _block(self) -> list[float]:
        return self.rng.random(_BLOCK).tolist()

    def next(self) -> float:
        i = self._i  # (_take inlined: the hottest draw of a run)
        if i == len(self._buf):
            self._refill()
            i = self._i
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


class SharedUniforms:
    """``Uniforms`` whose buffer is a numpy array that compiled loops draw from too
    (``compiled.speaking_draws``): the same blocks of ``_BLOCK`` draws at the same points
    of the generator's stream, the last two blocks kept (``tell`` and ``seek`` as in
    ``Uniforms``). ``state`` holds the next draw's index in ``buf``, how much of ``buf`` is
    filled, and the absolute position of ``buf[0]``, where the loops update them."""

    __slots__ = ("rng", "buf", "state")

    def __init__(self, rng: np.random.Generator) -> None:
        self.rng = rng
        self.buf = np.empty(2 * _BLOCK)
        self.state = np.zeros(3, dtype=np.int64)  # (next index, filled, start)

    def next(self) -> float:
        i, filled, _ = self.state.tolist()
        if i == filled:
            if filled == 2 * _BLOCK:  # keep the last block
                self.buf[:_BLOCK] = self.buf[_BLOCK:]
                self.state[2] += _BLOCK
                i = filled = _BLOCK
            self.buf[filled:filled + _BLOCK] = self.rng.random(_BLOCK)
            self.state[1] = filled + _BLOCK
        self.state[0] = i + 1
        return float(self.buf[i])

    # (drawn from ``next`` as there)
    index = Uniforms.index
    steps = Uniforms.steps

    def tell(self) -> int:
        return int(self.state[2] + self.state[0])

    def seek(self, position: int) -> None:
        i = position - int(self.state[2])
        if not 0 <= i <= int(self.state[1]):
            raise ValueError(f"cannot seek to draw {position}: only the last two blocks kept")
        self.state[0] = i


class AheadUniforms:
    """``Uniforms`` of a generator nothing else draws from, in a numpy array that compiled
    loops draw from too: blocks are drawn ahead of need (``ahead``), so that a loop
    never needs the generator (passing one to a compiled function costs tens of
    microseconds). The draws are those of ``Uniforms`` on that generator, whenever the
    blocks are drawn. ``state`` holds the next draw's index in ``buf`` and how much of
    ``buf`` is filled, where the loops update them (no ``tell`` or ``seek``)."""

    __slots__ = ("rng", "buf", "state")

    def __init__(self, rng: np.random.Generator) -> None:
        self.rng = rng
        self.buf = np.empty(2 * _BLOCK)
        self.state = np.zeros(2, dtype=np.int64)  # (next index, filled)

    def ahead(self, m: int) -> None:
        """At least ``m`` draws in ``buf`` from the next one on."""
        i, filled = self.state.tolist()
        if filled - i >= m:
            return
        left = filled - i
        blocks = -(-(m - left) // _BLOCK)
        size = left + blocks * _BLOCK
        buf = self.buf if size <= len(self.buf) else np.empty(2 * size)
        buf[:left] = self.buf[i:filled]
        buf[left:size] = self.rng.random(size - left)
        self.buf = buf
        self.state[:] = (0, size)

    def next(self) -> float:
        i, filled = self.state.tolist()
        if i == filled:
            self.ahead(1)
            i = 0
        self.state[0] = i + 1
        return float(self.buf[i])

    # (drawn from ``next`` as there)
    index = Uniforms.index
    steps = Uniforms.steps


class DiscPoints(Uniforms):
    """Points uniform in the unit disc (visit targets, docs/model.md §4.5), as ``(x, y)``.
    The buffer holds the x and the y in two lists of floats (not a tuple per point: 10000
    robots keep millions of buffered points, which the garbage collector would walk)."""

    __slots__ = ("_ys",)

    def __init__(self, rng: np.random.Generator) -> None:
        super().__init__(rng)
        self._ys: list[float] = []

    @staticmethod
    def points(rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
        """A block of points: the x and the y."""
        u = rng.random((2, _BLOCK))
        radius = np.sqrt(u[0])
        angle = np.pi * (2.0 * u[1] - 1.0)
        cos_a, sin_a = compiled.cos_sin(angle)  # (the C library's, on every machine)
        return radius * cos_a, radius * sin_a

    def _block(self) -> tuple[list[float], list[float]]:
        xs, ys = self.points(self.rng)
        return xs.tolist(), ys.tolist()

    def _extend(self, cut: int) -> None:
        xs, ys = self._block()
        self._buf = self._buf[cut:] + xs
        self._ys = self._ys[cut:] + ys

    def next(self) -> tuple[float, float]:
        i = self._take()
        return self._buf[i], self._ys[i]


class AheadDiscPoints:
    """``DiscPoints`` in numpy arrays that compiled loops draw from too
    (``compiled.loop_rounds``): the same blocks of points at the same places of the
    generator's stream, drawn ahead of need (``ahead``), since nothing else draws from
    that generator. ``tell`` and ``seek`` as in ``DiscPoints``: the block before the next
    draw is kept. ``state`` holds the next draw's index in ``xs``, how much of ``xs`` is
    filled, and the absolute position of ``xs[0]``, where the loops update them."""

    __slots__ = ("rng", "xs", "ys", "state")

    def __init__(self, rng: np.random.Generator) -> None:
        self.rng = rng
        self.xs = np.empty(2 * _BLOCK)
        self.ys = np.empty(2 * _BLOCK)
        self.state = np.zeros(3, dtype=np.int64)  # (next index, filled, start)

    def ahead(self, m: int) -> None:
        """At least ``m`` points in the buffers from the next one on."""
        i, filled, start = self.state.tolist()
        if filled - i >= m:
            return
        keep = max(0, i - _BLOCK)  # (the block before the next draw stays, for seek)
        left = filled - keep
        blocks = -(-(m - (filled - i)) // _BLOCK)
        size = left + blocks * _BLOCK
        if size > len(self.xs):
            xs, ys = np.empty(2 * size), np.empty(2 * size)
        else:
            xs, ys = self.xs, self.ys
        xs[:left] = self.xs[keep:filled]
        ys[:left] = self.ys[keep:filled]
        for b in range(left, size, _BLOCK):
            xs[b:b + _BLOCK], ys[b:b + _BLOCK] = DiscPoints.points(self.rng)
        self.xs, self.ys = xs, ys
        self.state[:] = (i - keep, size, start + keep)

    def next(self) -> tuple[float, float]:
        i, filled, _ = self.state.tolist()
        if i == filled:
            self.ahead(1)
            i = int(self.state[0])
        self.state[0] = i + 1
        return float(self.xs[i]), float(self.ys[i])

    def tell(self) -> int:
        return int(self.state[2] + self.state[0])

    def seek(self, position: int) -> None:
        i = position - int(self.state[2])
        if not 0 <= i <= int(self.state[1]):
            raise ValueError(f"cannot seek to draw {position}: only the block before the "
                             "next draw is kept")
        self.state[0] = i


class PerRobot:
    """One stream per robot, each created on first use (a swarm of 10000 robots does not
    pay for streams its robots never draw from)."""

    __slots__ = ("seed", "key", "wrap", "_items")

    def __init__(self, seed: int, key: int, n: int, wrap=None) -> None:
        self.seed, self.key, self.wrap = seed, key, wrap
        self._items: list = [None] * n

    def __getitem__(self, r: int):
        item = self._items[r]
        if item is None:
            rng = generator(self.seed, self.key, r)
            item = self._items[r] = rng if self.wrap is None else self.wrap(rng)
        return item

    def __len__(self) -> int:
        return len(self._items)


class Streams:
    """The run's random streams, one per purpose (docs/model.md §11): per robot walk,
    target, homing, visit-point, abandonment, nest, avoidance and dwell streams, and
    swarm-level placement, speaking and game streams."""

    def __init__(self, seed: int, n_robots: int) -> None:
        self.seed = seed
        key = {name: i for i, name in enumerate(STREAM_NAMES)}

        def per_robot(name: str, wrap=None) -> PerRobot:
            return PerRobot(seed, key[name], n_robots, wrap)

        self.placement = generator(seed, key["placement"])
        self.walk = per_robot("walk")
        self.target = per_robot("target", Uniforms)
        self.homing = per_robot("homing", Uniforms)
        self.visit_point = per_robot("visit_point", AheadDiscPoints)
        self.abandonment = per_robot("abandonment", Uniforms)
        self.nest = per_robot("nest", AheadUniforms)
        self.avoidance = per_robot("avoidance", Uniforms)
        self.dwell = per_robot("dwell", Uniforms)
        self.sensing = per_robot("sensing", Uniforms)
        self.speaking = generator(seed, key["speaking"])
        self.game = generator(seed, key["game"])
        self.failures = generator(seed, key["failures"])
        self.loss = generator(seed, key["loss"])
