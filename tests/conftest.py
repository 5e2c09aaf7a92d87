"""Shared fixtures: the default configuration and a few small recorded runs."""

from __future__ import annotations

import functools

import pytest

from abm.config import default_config
from abm.simulation import run


@pytest.fixture(scope="session")
def cfg():
    return default_config()


@functools.cache
def recorded_run(seed: int = 0, **overrides):
    """A run with trajectories recorded, as pandas frames (cached across tests)."""
    config = default_config().replace(record_trajectories=True, **overrides)
    result = run(config, seed)
    return {name: table.to_pandas() for name, table in result.tables.items()}
