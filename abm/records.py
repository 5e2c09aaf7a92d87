"""Columnar buffers of one run, turned into Arrow tables with the columns of sql/schema.sql.

Events are appended to plain lists (or kept as the numpy arrays of executed plans) during
the run and converted once, at its end, so the store can write each table in bulk.
"""

from __future__ import annotations

import json
from typing import Any

import numpy as np
import pyarrow as pa

from abm.context import CommitmentEvent, MessageRead
from abm.motion import (
    AREA_NAMES,
    H0,
    KIND,
    KIND_NAMES,
    N_COLUMNS,
    T0,
    T1,
    VX,
    VY,
    X0,
    Y0,
    Arena,
    W,
    cut_at,
    split_at_crossings,
    wrap_angle,
)
from abm.swarm import STATE_NAMES

_STATES = np.array(STATE_NAMES)
_AREAS = np.array(AREA_NAMES)
_KINDS = np.array(KIND_NAMES)


def _strings(codes: np.ndarray, names: np.ndarray) -> pa.Array:
    """Category codes as a dictionary-encoded string column; negative codes are NULL."""
    codes = np.asarray(codes, dtype=np.int32)
    mask = codes < 0
    indices = pa.array(np.where(mask, 0, codes), pa.int32(), mask=mask if mask.any() else None)
    return pa.DictionaryArray.from_arrays(indices, pa.array(names.tolist(), pa.string()))


class RunRecords:
    """Everything one run logs, buffered in columns until the run ends."""

    def __init__(self, keep_trajectories: bool, write_segments: bool = True) -> None:
        self.write_segments = write_segments
        self.messages: list[MessageRead] = []
        self.snapshot_rows: list[tuple] = []
        self.snapshot_extra: dict[str, list] = {}
        self.trajectory_log: list | None = [] if keep_trajectories else None
        self.tables_extra: dict[str, dict[str, Any]] = {}

    # ------------------------------------------------------------------ during the run
    def message(self, read: MessageRead) -> None:
        """A nest message read (the nest's sink)."""
        self.messages.append(read)

    def snapshot(self, t: float, counts: tuple[int, int, int], extra: dict[str, Any]) -> None:
        n_u, n_a, n_b = counts
        self.snapshot_rows.append((t, n_a, n_b, n_u))
        for key, value in extra.items():
            self.snapshot_extra.setdefault(key, []).append(value)

    def add_table(self, name: str, columns: dict[str, Any]) -> None:
        """A table of columns provided by a plug-in (e.g. the language game)."""
        self.tables_extra[name] = columns

    # ------------------------------------------------------------------ at the end
    def tables(self, run_id: str, run_row: dict[str, Any], arenas: list[tuple[float, Arena]],
               commitments: list[CommitmentEvent]) -> dict[str, pa.Table]:
        """Every table of the run; ``arenas``: (from when, the arena) for every epoch of a
        run whose sources change, one pair otherwise."""
        out = {"runs": runs_table([run_row])}
        out["commitment_events"] = _commitment_table(run_id, commitments)
        out["messages"] = _message_table(run_id, self.messages)
        out["snapshots"] = self._snapshot_table(run_id)
        if self.trajectory_log is not None and self.write_segments:
            out["segments"] = segments_table(run_id, self.trajectory_log, arenas)
        for name, columns in self.tables_extra.items():
            out[name] = with_run_id(run_id, pa.table(columns))
        return out

    def _snapshot_table(self, run_id: str) -> pa.Table:
        rows = self.snapshot_rows
        t, n_a, n_b, n_u = (np.asarray(c) for c in zip(*rows, strict=True))
        columns = {
            "t": pa.array(t, pa.float64()),
            "n_a": pa.array(n_a, pa.int32()),
            "n_b": pa.array(n_b, pa.int32()),
            "n_u": pa.array(n_u, pa.int32()),
        }
        columns.update({k: pa.array(v) for k, v in self.snapshot_extra.items()})
        return with_run_id(run_id, pa.table(columns))


def _commitment_table(run_id: str, rows: list[CommitmentEvent]) -> pa.Table:
    cols = list(zip(*rows, strict=True)) if rows else [()] * 6
    t, robot, old, new, cause, partner = (np.asarray(c) for c in cols)
    partner = np.asarray(partner, dtype=np.int64)
    return with_run_id(run_id, pa.table({
        "t": pa.array(t, pa.float64()),
        "robot": pa.array(robot, pa.int32()),
        "old_state": _strings(old, _STATES),
        "new_state": _strings(new, _STATES),
        "cause": pa.array(cause.astype(str) if len(cause) else [], pa.string()),
        "partner": pa.array(partner, pa.int32(), mask=partner < 0),
    }))


def _message_table(run_id: str, rows: list[MessageRead]) -> pa.Table:
    cols = list(zip(*rows, strict=True)) if rows else [()] * 8
    t, reader, sender, reader_state, sender_state, reader_in, sender_in, outcome = cols
    return with_run_id(run_id, pa.table({
        "t": pa.array(np.asarray(t, dtype=float), pa.float64()),
        "reader": pa.array(np.asarray(reader, dtype=np.int32), pa.int32()),
        "sender": pa.array(np.asarray(sender, dtype=np.int32), pa.int32()),
        "reader_state": _strings(np.asarray(reader_state, dtype=np.int64), _STATES),
        "sender_state": _strings(np.asarray(sender_state, dtype=np.int64), _STATES),
        "reader_in_nest": pa.array(np.asarray(reader_in, dtype=bool), pa.bool_()),
        "sender_in_nest": pa.array(np.asarray(sender_in, dtype=bool), pa.bool_()),
        "outcome": pa.array(list(outcome), pa.string()),
    }))


def with_run_id(run_id: str, table: pa.Table) -> pa.Table:
    column = pa.DictionaryArray.from_arrays(
        pa.array(np.zeros(table.num_rows, np.int32)), pa.array([run_id], pa.string()))
    return table.add_column(0, "run_id", column)


def segments_table(run_id: str, log: list[tuple[int, int, np.ndarray]],
                   arenas: Arena | list[tuple[float, Arena]]) -> pa.Table:
    """The executed segments of every robot, cut at every area crossing (and, when the
    sources change during the run, at every change, each piece classed by the arena of
    its time).

    Zero-length segments are dropped; rows are ordered by robot, then time.
    """
    if isinstance(arenas, Arena):
        arenas = [(0.0, arenas)]
    if log:
        seg = np.concatenate([s for _, _, s in log])
        lengths = [len(s) for _, _, s in log]
        robots = np.repeat([r for r, _, _ in log], lengths)
        states = np.repeat([st for _, st, _ in log], lengths)
    else:
        seg = np.empty((0, N_COLUMNS))
        robots = states = np.empty(0, np.int64)
    keep = seg[:, T1] > seg[:, T0]
    seg, robots, states = seg[keep], robots[keep], states[keep]
    if len(arenas) > 1:
        seg, index = cut_at(seg, np.array([t for t, _ in arenas[1:]]))
        robots, states = robots[index], states[index]
    order = np.lexsort((seg[:, T0], robots))
    seg, robots, states = seg[order], robots[order], states[order]
    if len(arenas) == 1:
        split, areas, crossings = split_at_crossings(seg, arenas[0][1])
        parent = _parents(len(seg), crossings.segment)
    else:
        epoch = np.searchsorted([t for t, _ in arenas], seg[:, T0], side="right") - 1
        parts = []
        for k, (_, arena) in enumerate(arenas):
            rows = np.flatnonzero(epoch == k)
            piece, piece_areas, crossings = split_at_crossings(seg[rows], arena)
            parts.append((piece, piece_areas, rows[_parents(len(rows), crossings.segment)]))
        split = np.concatenate([p[0] for p in parts])
        areas = np.concatenate([p[1] for p in parts])
        parent = np.concatenate([p[2] for p in parts])
        order = np.lexsort((split[:, T0], robots[parent]))
        split, areas, parent = split[order], areas[order], parent[order]
    dt = split[:, T1] - split[:, T0]
    h0 = wrap_angle(split[:, H0])
    return with_run_id(run_id, pa.table({
        "robot": pa.array(robots[parent], pa.int32()),
        "t0": split[:, T0],
        "t1": split[:, T1],
        "x0": split[:, X0],
        "y0": split[:, Y0],
        "heading0": h0,
        "x1": split[:, X0] + split[:, VX] * dt,
        "y1": split[:, Y0] + split[:, VY] * dt,
        "heading1": h0 + split[:, W] * dt,
        "kind": _strings(split[:, KIND].astype(np.int64), _KINDS),
        "area": _strings(areas, _AREAS),
        "state": _strings(states[parent], _STATES),
    }))


def _parents(n: int, crossing_rows: np.ndarray) -> np.ndarray:
    """Row of the unsplit array each split piece comes from (pieces stay in row order)."""
    pieces = np.ones(n, np.int64)
    np.add.at(pieces, crossing_rows, 1)
    return np.repeat(np.arange(n), pieces)


def runs_table(rows: list[dict[str, Any]]) -> pa.Table:
    """Rows of the runs table (configuration keys flattened into columns)."""
    flat = []
    for row in rows:
        row = dict(row)
        config = row.pop("config")
        row["config_json"] = json.dumps(config, sort_keys=True)
        # structured keys (lists of sources or events) as JSON text columns
        row.update({k: json.dumps(v) if isinstance(v, list | tuple | dict) else v
                    for k, v in config.items()})
        flat.append(row)
    return pa.Table.from_pylist(flat)
