"""Language games, one module each, registered in ``abm.registry.GAMES``.

A new game is one module with a ``LanguageGame`` subclass decorated with
``@GAMES.register("name")``; the config key ``game`` accepts every registered name.
"""

from __future__ import annotations

from abm.games.base import LanguageGame
from abm.games.category import CategoryGame
from abm.games.naming import ClassicGame, SpatialGame

__all__ = ["CategoryGame", "ClassicGame", "LanguageGame", "SpatialGame"]
