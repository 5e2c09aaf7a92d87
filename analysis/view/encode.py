"""Compact columns for the page: quantised integers, delta-coded, byte-shuffled, deflated.

A *chunk* is what the page's data model ingests (``Model.append`` in ``view.js``): named
tables of equal-length columns packed into one binary blob, plus a little JSON. The
initial page embeds one chunk holding the whole run; the live mode (``live.py``) sends
more chunks of the same format (segments and events appended in time order).

Each column is stored as integers of the smallest fitting type: physical value =
integer * ``scale`` (after a running sum when ``delta``). ``shuffle`` stores the bytes of
the integers plane by plane (all first bytes, then all second bytes, ...), which lets
deflate find the runs of zero high bytes that small deltas have.
"""

from __future__ import annotations

import base64
import zlib
from dataclasses import dataclass, field
from typing import Any

import numpy as np

_INT_TYPES = [np.int8, np.uint8, np.int16, np.uint16, np.int32, np.uint32]
_JS_NAMES = {np.dtype(t): np.dtype(t).name for t in _INT_TYPES}
_JS_NAMES[np.dtype(np.float64)] = "float64"
_JS_NAMES[np.dtype(np.float32)] = "float32"


def smallest_int_type(values: np.ndarray) -> np.dtype:
    """The narrowest integer dtype holding every value (int32 range at most)."""
    if values.size == 0:
        return np.dtype(np.int8)
    lo, hi = int(values.min()), int(values.max())
    for t in _INT_TYPES:
        info = np.iinfo(t)
        if info.min <= lo and hi <= info.max:
            return np.dtype(t)
    raise ValueError(f"values {lo}..{hi} do not fit in 32 bits")


@dataclass
class ChunkWriter:
    """Collects quantised columns; ``finish`` packs them into one chunk (a dict for JSON)."""

    compress: bool = True
    tables: dict[str, dict[str, Any]] = field(default_factory=dict)
    _parts: list[bytes] = field(default_factory=list)
    _offset: int = 0

    def table(self, name: str, n: int, **extra: Any) -> None:
        self.tables[name] = {"n": int(n), "columns": {}, **extra}

    def column(self, table: str, name: str, values, scale: float = 1.0, delta: bool = False,
               null: float | None = None) -> None:
        """Add a column: ``values`` / ``scale`` rounded to integers (NaN -> ``null``)."""
        spec = self.tables[table]
        values = np.asarray(values, dtype=float)
        if len(values) != spec["n"]:
            raise ValueError(f"{table}.{name}: {len(values)} values, expected {spec['n']}")
        if null is not None:
            values = np.where(np.isnan(values), null * scale, values)
        ints = np.rint(values / scale).astype(np.int64)
        if delta and len(ints):
            ints = np.diff(ints, prepend=0)
        dtype = smallest_int_type(ints)
        data = np.ascontiguousarray(ints.astype(dtype))
        shuffle = dtype.itemsize > 1
        raw = (data.view(np.uint8).reshape(-1, dtype.itemsize).T.tobytes() if shuffle
               else data.tobytes())
        pad = (-self._offset) % 8
        if pad:
            self._parts.append(b"\0" * pad)
            self._offset += pad
        col = {"dtype": _JS_NAMES[dtype], "offset": self._offset, "bytes": len(raw),
               "scale": scale, "delta": delta, "shuffle": shuffle}
        if null is not None:
            col["null"] = null
        spec["columns"][name] = col
        self._parts.append(raw)
        self._offset += len(raw)

    def finish(self, **extra: Any) -> dict[str, Any]:
        blob = b"".join(self._parts)
        packed = zlib.compress(blob, 6) if self.compress else blob
        return {"codec": "deflate" if self.compress else "raw", "size": len(blob),
                "blob": base64.b64encode(packed).decode("ascii"), "tables": self.tables,
                **extra}


def decode_column(chunk: dict[str, Any], table: str, name: str) -> np.ndarray:
    """The page's decoding, in Python (for tests): the physical values of one column."""
    blob = base64.b64decode(chunk["blob"])
    if chunk["codec"] == "deflate":
        blob = zlib.decompress(blob)
    col = chunk["tables"][table]["columns"][name]
    n = chunk["tables"][table]["n"]
    dtype = np.dtype(col["dtype"])
    raw = np.frombuffer(blob, np.uint8, col["bytes"], col["offset"])
    if col["shuffle"]:
        raw = raw.reshape(dtype.itemsize, n).T.copy()
    ints = np.frombuffer(raw.tobytes(), dtype).astype(np.int64)
    if col["delta"]:
        ints = np.cumsum(ints)
    out = ints * col["scale"]
    if "null" in col:
        out = np.where(ints == round(col["null"]), np.nan, out)
    return out
