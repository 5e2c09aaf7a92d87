"""The engine side of a language game: who speaks when, who hears what (docs/model.md §5).

At every control step after warm-up each robot speaks with probability ``P_s``. Rather
than polling every step, the process draws the number of steps until the next step in
which at least one robot speaks (geometric, ``q = 1 - (1 - P_s)^N``), then the speakers
of that step (each robot independently, conditioned on at least one). All broadcasts of
the step are collected before any hearer resolves; each robot within ``d_comm`` of one
or more speakers hears exactly one of their messages, chosen uniformly. Every played
game is an interaction edge of the ``games`` table. The engine never looks inside a
message: the game says what is spoken and what hearing it does.

Reads: the context, the swarm's positions and states. Emits: played games (its log, the
``games`` table) and the convergence instant (to the run's control).
"""

from __future__ import annotations

import math
from bisect import bisect_left
from itertools import accumulate
from operator import itemgetter

import numpy as np
import pyarrow as pa
import simpy

from abm import compiled
from abm.context import RunContext, RunControl, SwarmView
from abm.games.base import LanguageGame
from abm.streams import SharedUniforms
from abm.swarm import BRUTE_FORCE_N, STATE_NAMES, UNCOMMITTED


class GamesLog:
    """The played games in columns of machine numbers (about 70 bytes a game instead of a
    Python tuple's 350: 10000 robots play millions of games), which compiled loops write
    to as well (``reserve``). Rows are appended as tuples and moved into the columns a
    block at a time. Reads as a sequence of the rows ``(t, speaker, hearer, word,
    outcome, speaker_state, hearer_state, speaker_in_nest, hearer_in_nest, speaker_x,
    speaker_y, hearer_x, hearer_y)``: fields ``FLOATS`` in the rows of ``floats``,
    ``IDS`` in those of ``ids``, ``CODES`` (the outcome's code into ``outcomes``, the
    states, the two in-nest flags) in those of ``codes``; ``size[0]`` rows so far."""

    FLOATS = (0, 9, 10, 11, 12)
    IDS = (1, 2, 3)
    CODES = (4, 5, 6, 7, 8)
    N_FIELDS = 13
    BLOCK = 4096
    _getters = [itemgetter(k) for k in range(N_FIELDS)]
    _place = {k: (part, row) for part, fields in enumerate((FLOATS, IDS, CODES))
              for row, k in enumerate(fields)}

    def __init__(self) -> None:
        self.floats = np.zeros((len(self.FLOATS), self.BLOCK))
        self.ids = np.zeros((len(self.IDS), self.BLOCK), dtype=np.int64)
        self.codes = np.zeros((len(self.CODES), self.BLOCK), dtype=np.int8)
        self.size = np.zeros(1, dtype=np.int64)
        self.outcomes: list[str] = []           # outcome names, by code
        self._outcome_code: dict[str, int] = {}
        self._pending: list[tuple] = []

    def append(self, row: tuple) -> None:
        self._pending.append(row)
        if len(self._pending) >= self.BLOCK:
            self._flush()

    def rows(self) -> list[tuple]:
        """The list of rows not yet in the columns, to append rows to in a loop (a list's
        ``append`` costs a third of this log's); then ``settle``."""
        return self._pending

    def settle(self) -> None:
        """Move the appended rows into the columns once they fill a block."""
        if len(self._pending) >= self.BLOCK:
            self._flush()

    def code(self, outcome: str) -> int:
        """The code of ``outcome`` (a new one gets the next)."""
        code = self._outcome_code.get(outcome)
        if code is None:
            code = self._outcome_code[outcome] = len(self.outcomes)
            self.outcomes.append(outcome)
        return code

    def reserve(self, m: int) -> None:
        """Room in the columns for ``m`` more rows, after the rows appended so far (for a
        compiled loop to write at ``size[0]``)."""
        if self._pending:
            self._flush()
        if int(self.size[0]) + m > self.floats.shape[1]:
            self._room(m)

    def _room(self, m: int) -> None:
        need = int(self.size[0]) + m
        have = self.floats.shape[1]
        if need <= have:
            return
        while have < need:
            have *= 2
        for name in ("floats", "ids", "codes"):
            old = getattr(self, name)
            new = np.zeros((old.shape[0], have), dtype=old.dtype)
            new[:, :old.shape[1]] = old
            setattr(self, name, new)

    def _flush(self) -> None:
        rows, self._pending = self._pending, []
        if not rows:
            return
        m = len(rows)
        self._room(m)
        n = int(self.size[0])
        # a column at a time (half the cost of zip(*rows))
        cols = [list(map(get, rows)) for get in self._getters]
        cols[4] = list(map(self.code, cols[4]))
        for part, fields in ((self.floats, self.FLOATS), (self.ids, self.IDS),
                             (self.codes, self.CODES)):
            part[:, n:n + m] = [cols[k] for k in fields]
        self.size[0] = n + m

    def __len__(self) -> int:
        return int(self.size[0]) + len(self._pending)

    def __getitem__(self, i: int) -> tuple:
        n = len(self)
        if i < 0:
            i += n
        if not 0 <= i < n:
            raise IndexError("games log index out of range")
        stored = int(self.size[0])
        if i >= stored:
            return self._pending[i - stored]
        row: list = [None] * self.N_FIELDS
        for part, fields in ((self.floats, self.FLOATS), (self.ids, self.IDS),
                             (self.codes, self.CODES)):
            for k, value in zip(fields, part[:, i].tolist(), strict=True):
                row[k] = value
        row[4] = self.outcomes[row[4]]
        for k in (7, 8):
            row[k] = bool(row[k])
        return tuple(row)

    def __iter__(self):
        return (self[i] for i in range(len(self)))

    def __eq__(self, other: object) -> bool:
        return list(self) == list(other) if isinstance(other, list | GamesLog) else NotImplemented

    __hash__ = None  # type: ignore[assignment]

    def array(self, k: int) -> np.ndarray:
        """Field ``k`` as a numpy array (a copy: the log may grow on)."""
        self._flush()
        part, row = self._place[k]
        return (self.floats, self.ids, self.codes)[part][row, :int(self.size[0])].copy()

    def outcome_names(self) -> list[str]:
        self._flush()
        return self.outcomes


class Speaking:
    """The speaking process and the log of played games."""

    BATCH = True  # False: every step by ``step`` (the reference of ``_batch``, for tests)
    AHEAD = 64  # speaking steps drawn ahead at most (``_draw_ahead``)

    def __init__(self, ctx: RunContext, env: simpy.Environment, swarm: SwarmView,
                 game: LanguageGame, control: RunControl) -> None:
        cfg = ctx.config
        self.ctx = ctx
        self.env = env
        self.swarm = swarm
        self.game = game
        self.control = control
        self.hear_while_speaking = cfg.hear_while_speaking
        # option uncommitted_play (docs/model.md §12.2): what uncommitted robots play
        self.uncommitted_speak = cfg.uncommitted_play == "speak_hear"
        self.uncommitted_hear = cfg.uncommitted_play != "none"
        self.loss = cfg.message_loss  # docs/model.md §16.5
        self.loss_rng = ctx.streams.loss
        self.failures = cfg.failure_fraction > 0 or cfg.failure_rate > 0
        self.p = cfg.p_s
        self.n = cfg.n_robots
        self.d_comm = cfg.d_comm
        self.d2 = cfg.d_comm**2
        self.r2 = ctx.arena.radius**2
        self.u = SharedUniforms(ctx.streams.speaking)
        self.rng = ctx.streams.speaking
        self.log = GamesLog()
        self._everyone = np.ones(self.n, dtype=bool)
        self._one = np.zeros(1, dtype=np.int64)  # the speaker of a one-speaker step
        self.n_steps = 0
        self.inline_steps = 0  # speaking steps taken without a SimPy event (``loop``)
        # one-speaker steps due before the next event taken together (``_batch``): under
        # the default options, in a swarm small enough for every robot to be a candidate
        self.batched = (self.BATCH and self.uncommitted_speak and self.uncommitted_hear
                        and not self.failures and self.loss == 0.0 and self.n <= BRUTE_FORCE_N
                        and self.p < 1.0)
        # ... and played by the game at once (``_lone_batch``), if it can: the log's
        # outcome codes are the game's
        self.lone = self.batched and game.plays_lone_steps
        for outcome in game.outcome_names if self.lone else ():
            self.log.code(outcome)
        self._spoke = np.zeros(0, dtype=bool)
        self._words = np.zeros(0, dtype=np.int64)  # (the batch's games: word, outcome)
        self._outcomes = np.zeros(0, dtype=np.int64)
        # P(at least one speaker in a step), and log(1 - p) for the first speaker's index
        self.q = -math.expm1(self.n * math.log1p(-self.p)) if self.p < 1 else 1.0
        self.log1m_p = math.log1p(-self.p) if self.p < 1 else -math.inf
        # the steps drawn ahead (``_next_step``), in reverse order, and the compiled
        # draws' buffers
        self._step = 0
        self._ahead: list[tuple[float, list[int]]] = []
        self._steps_out = np.empty(self.AHEAD, dtype=np.int64)
        self._speakers_out = np.empty((self.AHEAD, 2), dtype=np.int64)
        self._extras = np.zeros(2, dtype=np.int64)

    def start(self) -> None:
        if self.game.speaks and self.p > 0:
            self.env.process(self.loop())

    def speakers(self) -> list[int]:
        """The robots speaking in a step known to have at least one speaker (the reference
        of ``compiled.speaking_draws``, which the steps draw ahead with)."""
        p, n = self.p, self.n
        if p >= 1.0:
            return list(range(n))
        # smallest speaker index i: P(i <= k | any) = (1 - (1 - p)^(k + 1)) / q
        u = self.u.next()
        first = math.ceil(math.log1p(-u * self.q) / self.log1m_p) - 1
        first = min(max(first, 0), n - 1)
        # each later robot speaks independently: a binomial count, uniformly placed
        later = n - first - 1
        extra = int(self.rng.binomial(later, p)) if later else 0
        if extra == 0:
            return [first]
        if extra == 1:  # choice(later, 1, replace=False) makes this one draw, at a fifth
            return [first, int(self.rng.integers(later)) + first + 1]  # of its cost
        rest = self.rng.choice(later, extra, replace=False) + first + 1
        return [first, *sorted(rest.tolist())]

    def loop(self):
        """The speaking steps. A step due before every scheduled event is taken at once,
        the clock moved to it, without a timeout: SimPy would have handled nothing in
        between, so the order of everything is the same, at the cost of an event fewer
        (``inline_steps`` counts them; the run's ``n_events`` includes them).

        The steps and their speakers come drawn ahead (``_next_step``). With ``batched``,
        a step of one speaker and the one-speaker steps due after it and before the next
        event are taken together by ``_batch``: their receptions in one compiled call.
        Nothing moves or changes state between them (no event comes between; hearing
        changes only the language). With ``lone`` (a game that plays such steps itself),
        ``_lone_loop`` takes the steps instead (it never returns)."""
        env = self.env
        # (a SimPy whose clock is not ``_now`` gets a timeout for every step)
        inline = isinstance(getattr(env, "_now", None), int | float)
        if self.lone and inline:
            yield from self._lone_loop()
        self._step = self.ctx.clock.steps_after(self.ctx.config.t_warmup) - 1
        batched = self.batched and inline
        drawn: list[tuple[float, list[int]]] = []  # steps put back, in order
        next_step = self._next_step
        while True:  # after convergence games go on (all successes), for the topology
            t, speakers = drawn.pop(0) if drawn else next_step()
            if inline and env.now < t < env.peek():  # strictly: an event due at t goes first
                env._now = t  # (SimPy's clock: what a timeout's step would have set)
                self.inline_steps += 1
            else:
                yield env.timeout(max(0.0, t - env.now))
            if not batched or drawn or len(speakers) > 1:
                self.step(t, speakers)
                continue
            peek = env.peek()
            times, who = [t], [speakers[0]]
            while True:  # the one-speaker steps after it, due before the next event
                t, speakers = next_step()
                if not t < peek or len(speakers) > 1:
                    drawn.append((t, speakers))
                    break
                times.append(t)
                who.append(speakers[0])
            drawn[:0] = self._batch(times, who)

    def _lone_loop(self):
        """``loop`` with ``lone``: the steps drawn ahead kept in arrays (``speaking_draws``'
        blocks, each ending at the first step of several speakers), and the one-speaker
        steps due before the next event played by ``_lone_batch`` from a slice of them,
        found by bisection. The same steps, clock and counts as ``loop``: a block's end
        only splits a batch in two, the second taken inline."""
        env = self.env
        tau = self.ctx.clock.tau
        self._step = self.ctx.clock.steps_after(self.ctx.config.t_warmup) - 1
        steps, speakers, extras = self._steps_out, self._speakers_out, self._extras
        j = n = lone = 0
        while True:
            if j == n:  # the next block of steps
                n = compiled.speaking_draws(self.u.buf, self.u.state, self.rng, self._step,
                                            self.q, self.p, self.log1m_p, self.n, steps,
                                            speakers, extras)
                self._step = int(steps[n - 1])
                t_arr = steps[:n] * tau  # (``StepClock.time_of``'s products)
                times = t_arr.tolist()
                who = speakers[:n, 0].copy()
                last = speakers[n - 1].tolist()
                several = last[1] >= 0 or extras[1] > 1
                lone = n - 1 if several else n  # the one-speaker steps
                j = 0
            t = times[j]
            if env.now < t < env.peek():  # strictly: an event due at t goes first
                env._now = t  # (SimPy's clock: what a timeout's step would have set)
                self.inline_steps += 1
            else:
                yield env.timeout(max(0.0, t - env.now))
            if j == lone:  # the block's last step, of several speakers
                later, extra = extras.tolist()
                if extra > 1:  # its later speakers: a choice without replacement
                    rest = self.rng.choice(later, extra, replace=False) + last[0] + 1
                    last[1:] = sorted(rest.tolist())
                self.step(t, last)
                j += 1
                continue
            end = bisect_left(times, env.peek(), j + 1, lone)
            j += self._lone_batch(t_arr[j:end], who[j:end])

    def _next_step(self) -> tuple[float, list[int]]:
        """The next speaking step: its time and its speakers, as ``u.steps(q)`` and
        ``speakers`` draw them, one step after the other. They are drawn ahead, up to the
        first step of several speakers: only such a step's receptions draw from the
        speaking stream (``deliver``: which speaker a robot hearing several hears), so the
        draws are those of the steps drawn when each is due."""
        ahead = self._ahead
        if not ahead:
            self._draw_ahead()
        return ahead.pop()

    def _draw_ahead(self) -> None:
        """The next steps (``compiled.speaking_draws``), into ``_ahead`` in reverse order."""
        time_of = self.ctx.clock.time_of
        if self.p >= 1.0:  # every robot speaks at every step: nothing drawn
            self._step += 1
            self._ahead.append((time_of(self._step), list(range(self.n))))
            return
        steps, speakers, extras = self._steps_out, self._speakers_out, self._extras
        k = compiled.speaking_draws(self.u.buf, self.u.state, self.rng, self._step, self.q,
                                    self.p, self.log1m_p, self.n, steps, speakers, extras)
        at = steps[:k].tolist()
        first, second = speakers[:k].T.tolist()
        self._step = at[-1]
        steps_ahead = [(time_of(s), [a] if b < 0 else [a, b])
                       for s, a, b in zip(at, first, second, strict=True)]
        later, extra = extras.tolist()
        if extra > 1:  # the last step's later speakers: a choice without replacement
            rest = self.rng.choice(later, extra, replace=False) + first[-1] + 1
            steps_ahead[-1][1][1:] = sorted(rest.tolist())
        self._ahead.extend(reversed(steps_ahead))

    def _batch(self, times: list[float], who: list[int]) -> list[tuple[float, list[int]]]:
        """Steps of one speaker each (``who[k]`` at ``times[k]``), the first due now and
        the others before the next event: each as ``step`` takes it, their receptions
        from one compiled call. The steps left (an event came due before them: the run
        stopped at convergence), for ``loop`` to take one by one."""
        env, game, swarm = self.env, self.game, self.swarm
        counts, heard, sx, sy, hx, hy = swarm.lone_receptions(times, who, self.d2)
        states = swarm.state.tolist()
        heard_states = list(map(states.__getitem__, heard))
        first = 0
        for k, t in enumerate(times):
            if k:
                if not t < env.peek():
                    return [(t_left, [s_left]) for t_left, s_left in
                            zip(times[k:], who[k:], strict=True)]
                env._now = t
                self.inline_steps += 1
            s = who[k]
            end = first + counts[k]
            game.begin_step(t)
            message = game.message(s, t)
            self.n_steps += 1
            if message is not None and end > first:
                self._hear_one(t, s, message, sx[k], sy[k], states[s], heard, heard_states,
                               hx, hy, first, end)
            first = end
            game.end_step(t)
            if game.converged:
                self.control.on_converged(t)
        return []

    def _lone_batch(self, t_arr: np.ndarray, who: np.ndarray) -> int:
        """``_batch``'s steps ``who[k]`` at ``t_arr[k]``, the first due now, played by the
        game at once
        (``LanguageGame.lone_steps``), their games written to the log by one compiled
        call: the same games, log and clock as ``_batch``. Returns the steps played (all
        but those after the run stopped at convergence)."""
        env, game, swarm, log = self.env, self.game, self.swarm, self.log
        n = len(t_arr)
        h, receptions, positions = swarm.lone_reception_arrays(t_arr, who, self.d2)
        if len(self._spoke) < n or len(self._words) < h:
            self._spoke = np.zeros(2 * n, dtype=bool)
            self._words = np.zeros(2 * h, dtype=np.int64)
            self._outcomes = np.zeros(2 * h, dtype=np.int64)
        words, outcomes = self._words, self._outcomes
        k = 0
        while True:
            k = game.lone_steps(t_arr, who, receptions, k, self._spoke, words, outcomes)
            t = float(t_arr[k - 1])
            if k > 1:  # (the first step is due now: the loop moved the clock to it)
                env._now = t
            if game.converged:
                self.control.on_converged(t)
            if k == n or not t_arr[k] < env.peek():
                break
        self.n_steps += k
        self.inline_steps += k - 1
        log.reserve(h)
        compiled.lone_games_log(t_arr, who, receptions, positions, k, swarm.state,
                                self._spoke, words, outcomes, self.r2, log.floats, log.ids,
                                log.codes, log.size)
        return k

    def step(self, t: float, speakers) -> None:
        """One control step: collect every broadcast, then let each hearer resolve one."""
        game = self.game
        game.begin_step(t)
        said = []
        if self.uncommitted_speak is False:  # option uncommitted_play: hear or none
            state = self.swarm.state
            speakers = [s for s in speakers if state[s] != UNCOMMITTED]
        if self.failures:  # a failed robot says nothing
            working = self.swarm.working
            speakers = [s for s in speakers if working[s]]
        for s in speakers:
            message = game.message(s, t)
            if message is not None:
                said.append((s, message))
        self.n_steps += 1
        if said:
            self.deliver(t, said)
        game.end_step(t)
        if game.converged:
            self.control.on_converged(t)

    def _lose(self, heard: np.ndarray, n_options: np.ndarray,
              options: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Option message_loss: drop each reception independently, one draw per reception
        in (speaker, robot) order, whatever the candidates; the receptions left, in the
        form of ``compiled.hearers``."""
        robot = np.repeat(heard, n_options)
        order = np.lexsort((robot, options))  # (speaker, robot) order
        lost = np.empty(len(options), dtype=bool)
        lost[order] = self.loss_rng.random(len(options)) < self.loss
        options, robot = options[~lost], robot[~lost]
        heard, n_options = np.unique(robot, return_counts=True)
        return heard, n_options, options

    def deliver(self, t: float, said: list[tuple[int, object]]) -> None:
        """Each robot within ``d_comm`` of a speaker hears one message, chosen uniformly
        among the speakers it hears. Only the speakers' neighbourhoods are evaluated (the
        swarm's spatial index gives the candidates, in robot order; the exact range test
        of one compiled loop decides), so a step costs what those neighbourhoods hold,
        whatever N."""
        swarm = self.swarm
        if len(said) == 1:  # (the common case: no array made)
            who = self._one
            who[0] = said[0][0]
        else:
            who = np.array([s for s, _ in said], dtype=np.int64)
        if swarm.n <= BRUTE_FORCE_N:  # a small swarm: every robot is a candidate
            ids, loc = swarm.all_robots, who
            n_heard, n_opt, xy, out = swarm.hearers(t, ids, loc, self.d2, self._listening(),
                                                    self.hear_while_speaking)
        else:  # sorted candidates, each speaker's place among them
            ids, loc, n_heard, n_opt, xy, out = swarm.step_hearers(
                t, who, self.d_comm, self.d2, self._listening(), self.hear_while_speaking)
        if n_heard == 0:
            return
        heard = out[0, :n_heard]
        if self.loss > 0.0:  # option message_loss: the receptions left
            heard, n_options, options = self._lose(heard, out[1, :n_heard],
                                                   out[2:].ravel()[:n_opt])
            if not len(heard):
                return
            hx, hy = xy[0, heard].tolist(), xy[1, heard].tolist()
        else:
            hx, hy = xy[2:4, :n_heard].tolist()  # (the hearers' positions, in order)
            if len(said) > 1:
                n_options, options = out[1, :n_heard], out[2:].ravel()
        robots = heard if ids is swarm.all_robots else ids[heard]
        robot, states = robots.tolist(), swarm.state[robots].tolist()
        if len(said) == 1:  # the common case: every hearer hears the one speaker
            s, message = said[0]
            i = int(loc[0])
            self._hear_one(t, s, message, float(xy[0, i]), float(xy[1, i]),
                           int(swarm.state[s]), robot, states, hx, hy, 0, len(robot))
            return
        r2 = self.r2
        game = self.game
        log = self.log
        append = log.rows().append  # (rows added in place; ``settle`` moves them on)
        speaker_x, speaker_y = xy[0, loc].tolist(), xy[1, loc].tolist()
        speaker_states = swarm.state[ids[loc]].tolist()
        u = self.u
        ends = list(accumulate(n_options.tolist()))  # (np.cumsum's, in Python ints)
        opts = options[:ends[-1]].tolist()
        first = 0
        chosen = []  # (the speaking stream's draws first: hearing draws from others)
        for end in ends:
            chosen.append(opts[first] if end - first == 1 else opts[first + u.index(end - first)])
            first = end
        played = game.hear_each(robot, [said[k][1] for k in chosen],
                                [said[k][0] for k in chosen], t)
        for hr, h_state, hxi, hyi, k, (word, outcome) in zip(robot, states, hx, hy, chosen,
                                                             played, strict=True):
            sx, sy = speaker_x[k], speaker_y[k]
            append((t, said[k][0], hr, word, outcome, speaker_states[k], h_state,
                    sx * sx + sy * sy < r2, hxi * hxi + hyi * hyi < r2, sx, sy, hxi, hyi))
        log.settle()

    def _hear_one(self, t: float, s: int, message: object, sx: float, sy: float,
                  speaker_state: int, robots: list[int], states: list[int],
                  hx: list[float], hy: list[float], first: int, end: int) -> None:
        """The games of a step of one speaker ``s`` (at ``sx, sy``): the hearers
        ``robots[first:end]`` (their states and positions at the same places of ``states``,
        ``hx``, ``hy``) hear its message, in that order."""
        game, log, r2 = self.game, self.log, self.r2
        append = log.rows().append  # (rows added in place; ``settle`` moves them on)
        speaker_in_nest = sx * sx + sy * sy < r2
        played = game.hear_each(robots[first:end], [message] * (end - first),
                                [s] * (end - first), t)
        for i, (word, outcome) in zip(range(first, end), played, strict=True):
            hxi, hyi = hx[i], hy[i]
            append((t, s, robots[i], word, outcome, speaker_state, states[i],
                    speaker_in_nest, hxi * hxi + hyi * hyi < r2, sx, sy, hxi, hyi))
        log.settle()

    def _listening(self) -> np.ndarray:
        """Which robots may hear now (options uncommitted_play and failures)."""
        swarm = self.swarm
        if self.uncommitted_hear and not self.failures:
            return self._everyone
        listen = swarm.working.copy() if self.failures else np.ones(swarm.n, dtype=bool)
        if not self.uncommitted_hear:
            listen &= swarm.state != UNCOMMITTED
        return listen

    def table(self) -> dict:
        log = self.log
        names = pa.array(list(STATE_NAMES))

        def states(k: int) -> pa.DictionaryArray:
            return pa.DictionaryArray.from_arrays(log.array(k).astype(np.int32), names)

        # the outcome names in order, whatever order the log met them in
        names_met = log.outcome_names()
        order = sorted(range(len(names_met)), key=names_met.__getitem__)
        recode = np.empty(len(order), dtype=np.int32)
        recode[order] = np.arange(len(order), dtype=np.int32)
        outcomes = pa.DictionaryArray.from_arrays(
            recode[log.array(4)], pa.array([names_met[k] for k in order], pa.string()))
        return {
            "t": log.array(0),
            "speaker": log.array(1).astype(np.int32),
            "hearer": log.array(2).astype(np.int32),
            "word": log.array(3).astype(np.int64),
            "outcome": outcomes,
            "speaker_state": states(5),
            "hearer_state": states(6),
            "speaker_in_nest": log.array(7).astype(bool),
            "hearer_in_nest": log.array(8).astype(bool),
            "speaker_x": log.array(9),
            "speaker_y": log.array(10),
            "hearer_x": log.array(11),
            "hearer_y": log.array(12),
        }
