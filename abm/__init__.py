"""A SimPy discrete-event simulator of a foraging robot swarm that names its food sources."""

from __future__ import annotations

import hashlib
from pathlib import Path

__version__ = "0.1.0"


# Modules that cannot change what a run produces (command line, benchmark, sweep driver,
# store): editing them must not make every stored run look like another engine's. The
# data-only packages configs/ and sql/ sit inside abm/ once installed (a wheel): their
# marker files are not engine either, so a wheel's fingerprint is the checkout's.
NOT_ENGINE = frozenset({"__init__.py", "bench.py", "cli.py", "store.py", "sweep.py",
                        "configs/__init__.py", "sql/__init__.py"})


def _fingerprint(root: Path = Path(__file__).parent) -> str:
    """A short hash of the engine's source files (every module of ``root`` that decides
    what a run produces): runs record which engine made them."""
    digest = hashlib.sha256()
    for path in sorted(root.rglob("*.py")):
        if path.relative_to(root).as_posix() in NOT_ENGINE:
            continue
        digest.update(path.relative_to(root).as_posix().encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()[:12]


CODE_VERSION = _fingerprint()
