"""Small constructed scenes: robots held still at chosen places, for rule tests."""

from __future__ import annotations

import numpy as np

from abm.config import default_config
from abm.motion import N_COLUMNS, ROTATE, T0, T1, X0, Y0
from abm.simulation import Simulation


def hold(x: float, y: float, t0: float = 0.0) -> np.ndarray:
    """A plan that keeps a robot at (x, y) for ever."""
    seg = np.zeros((1, N_COLUMNS))
    seg[0, T0], seg[0, T1], seg[0, X0], seg[0, Y0] = t0, 1e9, x, y
    seg[0, 8] = ROTATE
    return seg


def scene(positions, states=None, seed: int = 0, **config) -> Simulation:
    """A simulation whose robots stand at ``positions`` with commitment ``states``."""
    cfg = default_config().replace(n_robots=len(positions), **config)
    sim = Simulation(cfg, seed)
    for r, (x, y) in enumerate(positions):
        sim.swarm.set_plan(r, hold(x, y), 0.0)
    if states is not None:
        sim.swarm.state[:] = states
    return sim


def give(game, robot: int, *words: int) -> None:
    """Put existing words into a robot's inventory."""
    for w in words:
        game._add(robot, w, 0.0, "Re")
