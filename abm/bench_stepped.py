"""A time-stepped, vectorised numpy peer of the engine, for ``make bench-scale`` only.

The same foraging model (docs/model.md §3, §4: correlated random walk, homing, the
exploitation loop, reads in the nest with recruitment and cross-inhibition, discovery)
and the spatial naming game (§5), written the way a straightforward time-stepped
implementation would be: every robot's pose is advanced every control step
(``tau_c = 0.1 s``) with numpy arrays over the whole swarm, and neighbours are found by
distances from each reader or speaker to all robots (the rows of a distance matrix that
a step needs). It is a benchmark peer, not a second engine: its random draws are its own
(a run is not the engine's run of the same seed), it keeps no records beyond counters,
and its time semantics are the control-step grid's. Its purpose is an honest yardstick
for the cost of simulating N robots for T seconds by stepping.
"""

from __future__ import annotations

import math

import numpy as np

from abm.config import Config

ROT, STRAIGHT = 0, 1
WALK, HOME, TO_SOURCE, TO_NEST = 0, 1, 2, 3


def run_stepped(cfg: Config, seed: int) -> dict[str, float]:
    """Simulate ``cfg`` (foraging, and the spatial game's speaking when ``cfg.game`` is
    not ``none``) by stepping every ``tau_c`` up to ``t_max``; returns counters."""
    rng = np.random.default_rng(seed)
    n = cfg.n_robots
    world = cfg.world
    R, d = world.area_radius, world.source_distance
    centres = np.array([[0.0, 0.0], [-d, 0.0], [d, 0.0]])
    dt, v, omega = cfg.tau_c, world.speed, cfg.omega
    half = world.start_square / 2.0
    x = rng.uniform(-half, half, n)
    y = rng.uniform(-half, half, n)
    h = rng.uniform(-math.pi, math.pi, n)
    state = np.zeros(n, dtype=np.int64)            # 0 U, 1 A, 2 B
    task = np.full(n, WALK)
    mode = np.full(n, STRAIGHT)
    left = np.zeros(n)                              # time left in the current move
    turn_rate = np.zeros(n)
    tx = np.zeros(n)
    ty = np.zeros(n)
    reads = np.zeros(n, dtype=bool)
    in_area = np.full(n, -1)
    inventory: list[set[int]] = [set() for _ in range(n)]
    d2, r2 = cfg.d_comm**2, R * R
    words = games = messages = 0
    steps = int(round(cfg.t_max / dt))
    warm = int(round(cfg.t_warmup / dt))
    rho = cfg.crw_rho

    def target_in(area: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        u = rng.random((2, len(area)))
        rad = R * np.sqrt(u[0])
        ang = np.pi * (2.0 * u[1] - 1.0)
        return centres[area, 0] + rad * np.cos(ang), centres[area, 1] + rad * np.sin(ang)

    def head_for(idx: np.ndarray) -> None:
        """Rotate the shortest way towards (tx, ty), then go straight to it."""
        bearing = np.arctan2(ty[idx] - y[idx], tx[idx] - x[idx])
        turn = (bearing - h[idx] + math.pi) % (2 * math.pi) - math.pi
        mode[idx] = ROT
        left[idx] = np.abs(turn) / omega
        turn_rate[idx] = np.sign(turn) * omega

    for step in range(steps):
        # --- motion of every robot over one step
        rot = mode == ROT
        h[rot] += turn_rate[rot] * np.minimum(left[rot], dt)
        st = ~rot
        go = np.minimum(left, dt)
        x[st] += v * np.cos(h[st]) * go[st]
        y[st] += v * np.sin(h[st]) * go[st]
        left -= dt
        # --- areas and discovery
        dx = x[:, None] - centres[:, 0]
        dy = y[:, None] - centres[:, 1]
        inside = dx * dx + dy * dy < r2
        now_in = np.where(inside.any(axis=1), inside.argmax(axis=1), -1)
        entered = (now_in > 0) & (in_area != now_in)
        in_area = now_in
        if step > warm:
            for r in np.flatnonzero(entered).tolist():
                if cfg.game != "none" and not inventory[r]:
                    inventory[r].add(words)
                    words += 1
                if state[r] == 0:  # discovery: commit, finish the visit, then loop
                    state[r] = in_area[r]
                    task[r] = TO_SOURCE
                    one = np.array([r])
                    tx[one], ty[one] = target_in(state[one])
                    head_for(one)
        # --- homing of explorers
        if step > warm and cfg.p_return > 0:
            home = (task == WALK) & (state == 0) & (rng.random(n) < cfg.p_return)
            idx = np.flatnonzero(home)
            if len(idx):
                task[idx] = HOME
                tx[idx], ty[idx] = target_in(np.zeros(len(idx), dtype=np.int64))
                head_for(idx)
        # --- moves that ended this step
        done = np.flatnonzero(left <= 0.0)
        if len(done):
            rotating = done[mode[done] == ROT]
            straight = done[mode[done] == STRAIGHT]
            # a rotation ends: go straight (to the target, or the walk's run)
            walking = rotating[task[rotating] == WALK]
            mode[rotating] = STRAIGHT
            to_target = rotating[task[rotating] != WALK]
            left[to_target] = np.hypot(tx[to_target] - x[to_target],
                                       ty[to_target] - y[to_target]) / v
            left[walking] = np.abs(rng.normal(0.0, cfg.crw_sigma, len(walking)))
            # a straight run ends: the walk turns; a trip arrives
            walk = straight[task[straight] == WALK]
            u = rng.random(len(walk))
            turn = 2.0 * np.arctan((1 - rho) / (1 + rho) * np.tan(np.pi * (u - 0.5)))
            mode[walk] = ROT
            left[walk] = np.abs(turn) / omega
            turn_rate[walk] = np.sign(turn) * omega
            arrived = straight[task[straight] != WALK]
            at_nest = arrived[(task[arrived] == HOME) | (task[arrived] == TO_NEST)]
            at_source = arrived[task[arrived] == TO_SOURCE]
            if len(at_source):
                task[at_source] = TO_NEST
                tx[at_source], ty[at_source] = target_in(np.zeros(len(at_source), np.int64))
                head_for(at_source)
            if len(at_nest):
                if step > warm:
                    reads[at_nest] = rng.random(len(at_nest)) < cfg.p_read
                nest_in = in_area == 0
                for r in at_nest[reads[at_nest]].tolist():  # one read: senders in range
                    near = ((x - x[r]) ** 2 + (y - y[r]) ** 2 < d2) & nest_in
                    near[r] = False
                    senders = np.flatnonzero(near)
                    if len(senders) == 0:
                        continue
                    s = senders[rng.integers(len(senders))]
                    messages += 1
                    if state[s] != 0 and state[r] == 0 and rng.random() < cfg.p_rho:
                        state[r] = state[s]
                    elif state[s] != 0 and state[r] not in (0, state[s]) \
                            and rng.random() < cfg.p_sigma:
                        state[r] = 0
                reads[at_nest] = False
                loop = at_nest[state[at_nest] != 0]
                task[loop] = TO_SOURCE
                tx[loop], ty[loop] = target_in(state[loop])
                head_for(loop)
                explore = at_nest[state[at_nest] == 0]
                task[explore] = WALK
                new_h = rng.uniform(-math.pi, math.pi, len(explore))
                turn = (new_h - h[explore] + math.pi) % (2 * math.pi) - math.pi
                mode[explore] = ROT
                left[explore] = np.abs(turn) / omega
                turn_rate[explore] = np.sign(turn) * omega
        # --- speaking: each robot with probability P_s; hearers within d_comm
        if cfg.game != "none" and step > warm:
            speakers = np.flatnonzero(rng.random(n) < cfg.p_s)
            said = [(s, inventory[s]) for s in speakers.tolist() if inventory[s]]
            if said:
                who = np.array([s for s, _ in said])
                reach = (x[who, None] - x) ** 2 + (y[who, None] - y) ** 2 < d2
                reach[np.arange(len(who)), who] = False
                reach[:, who] = False
                for hearer in np.flatnonzero(reach.any(axis=0)).tolist():
                    options = np.flatnonzero(reach[:, hearer])
                    k = options[rng.integers(len(options))] if len(options) > 1 else options[0]
                    inv = said[k][1]
                    word = sorted(inv)[rng.integers(len(inv))] if len(inv) > 1 else next(iter(inv))
                    mine = inventory[hearer]
                    if word in mine:
                        mine.intersection_update({word})
                    else:
                        mine.add(word)
                    games += 1
    counts = np.bincount(state, minlength=3)
    return {"steps": steps, "words": words, "games": games, "messages": messages,
            "n_u": int(counts[0]), "n_a": int(counts[1]), "n_b": int(counts[2])}
