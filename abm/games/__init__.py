"""Language games, one module each, chosen by the config key ``game``.

A new game is one module implementing ``LanguageGame`` plus an entry in ``GAMES``.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from abm.games.base import LanguageGame
from abm.games.category import CategoryGame
from abm.games.naming import ClassicGame, SpatialGame

if TYPE_CHECKING:
    from abm.simulation import Simulation

GAMES: dict[str, type[LanguageGame]] = {
    "none": LanguageGame,
    "classic": ClassicGame,
    "spatial": SpatialGame,
    "category": CategoryGame,
}


def make_game(sim: Simulation) -> LanguageGame:
    """The game named by ``sim.config.game``."""
    return GAMES[sim.config.game](sim)
