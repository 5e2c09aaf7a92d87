"""Registries of the engine's plug-ins: foraging behaviours and language games.

A plug-in is a class registered once under a name (``@GAMES.register("classic")``); the
configuration's allowed values for ``behaviour`` and ``game`` are the registries' names,
so a new plug-in is selectable everywhere as soon as its module is imported. The built-in
plug-ins are imported on first use; modules named in the environment variable
``ABM_PLUGINS`` (comma-separated) are imported too, so spawned worker processes and Dask
workers see the same plug-ins as the driver (docs/extending.md).
"""

from __future__ import annotations

import importlib
import os
from collections.abc import Callable
from typing import Any

PLUGINS_ENV = "ABM_PLUGINS"


class Registry:
    """Name -> class, filled by the ``register`` decorator."""

    def __init__(self, kind: str, builtins: str) -> None:
        self.kind = kind
        self._builtins = builtins
        self._classes: dict[str, type] = {}
        self._loaded = False

    def _load(self) -> None:
        if self._loaded:
            return
        self._loaded = True
        importlib.import_module(self._builtins)
        for module in filter(None, (m.strip() for m in os.environ.get(PLUGINS_ENV, "").split(","))):
            importlib.import_module(module)

    def register(self, name: str) -> Callable[[type], type]:
        """Class decorator: make the class selectable as ``name``."""

        def add(cls: type) -> type:
            old = self._classes.get(name)
            if old is not None and (old.__module__, old.__qualname__) != (cls.__module__,
                                                                           cls.__qualname__):
                raise ValueError(f"{self.kind} {name!r} is already registered by "
                                 f"{old.__module__}.{old.__qualname__}")
            self._classes[name] = cls
            cls.name = name
            return cls

        return add

    def names(self) -> tuple[str, ...]:
        self._load()
        return tuple(self._classes)

    def get(self, name: str) -> Any:
        self._load()
        try:
            return self._classes[name]
        except KeyError:
            raise KeyError(f"{self.kind}: no plug-in named {name!r}; "
                           f"registered: {', '.join(self._classes)}") from None


BEHAVIOURS = Registry("behaviour", "abm.behaviour")
GAMES = Registry("game", "abm.games")
