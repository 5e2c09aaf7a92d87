"""Where and with what a run was made: recorded beside the engine fingerprint."""

from __future__ import annotations

import functools
import json
import platform
import socket
from datetime import UTC, datetime
from importlib import metadata

# the packages whose versions can change what a run produces
RESULT_PACKAGES = ("numpy", "simpy", "pyarrow")


@functools.cache
def provenance() -> dict[str, str]:
    """Python version, versions of the packages that shape results, and the host."""
    versions = {}
    for name in RESULT_PACKAGES:
        try:
            versions[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            versions[name] = "missing"
    return {
        "python_version": platform.python_version(),
        "packages": json.dumps(versions, sort_keys=True),
        "host": socket.gethostname(),
    }


def started_now() -> datetime:
    """The start instant of a run (UTC, naive, as DuckDB's TIMESTAMP holds it)."""
    return datetime.now(UTC).replace(tzinfo=None)
