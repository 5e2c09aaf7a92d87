"""Language games, one module each, chosen by the config key ``game``."""

from __future__ import annotations

from typing import TYPE_CHECKING

from abm.games.base import LanguageGame

if TYPE_CHECKING:
    from abm.simulation import Simulation


def make_game(sim: Simulation) -> LanguageGame:
    """The game named by ``sim.config.game``."""
    name = sim.config.game
    if name == "none":
        return LanguageGame(sim)
    raise NotImplementedError(f"game {name!r} is not implemented yet")
