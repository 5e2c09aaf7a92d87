"""A SimPy discrete-event simulator of a foraging robot swarm that names its food sources."""

from __future__ import annotations

import hashlib
from pathlib import Path

__version__ = "0.1.0"


def _fingerprint() -> str:
    """A short hash of the engine's source files: runs record which engine made them."""
    digest = hashlib.sha256()
    for path in sorted(Path(__file__).parent.rglob("*.py")):
        digest.update(path.relative_to(Path(__file__).parent).as_posix().encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()[:12]


CODE_VERSION = _fingerprint()
