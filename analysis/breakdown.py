"""Where the time of a sweep goes: the runs table's wall_s grouped by experiment."""

from __future__ import annotations

from abm.store import Store

BREAKDOWN_SQL = """
SELECT experiment, count(*) AS runs, sum(wall_s) AS wall_s, avg(wall_s) AS mean_s,
       max(wall_s) AS max_s, count(*) FILTER (WHERE NOT converged) AS unconverged,
       sum(n_events) AS events
FROM runs WHERE status = 'ok' GROUP BY experiment ORDER BY wall_s DESC
"""


def time_breakdown(store: Store) -> str:
    """A markdown table: per experiment, its runs, their summed and mean simulation
    wall-clock seconds (the runs table's ``wall_s``), its share of the total, and how
    many of its runs did not converge (those run to t_max; runs without a language game
    have no convergence and count in neither)."""
    df = store.query(BREAKDOWN_SQL)
    total = float(df.wall_s.sum()) or 1.0
    lines = ["| experiment | runs | simulation wall (s) | share | mean per run (s) | "
             "longest run (s) | not converged | SimPy events |",
             "|---|---|---|---|---|---|---|---|"]
    for r in df.itertuples():
        lines.append(f"| {r.experiment} | {r.runs} | {r.wall_s:.1f} | "
                     f"{r.wall_s / total:.1%} | {r.mean_s:.2f} | {r.max_s:.2f} | "
                     f"{int(r.unconverged)} | {int(r.events)} |")
    lines.append(f"| total | {int(df.runs.sum())} | {total:.1f} | 100% | | | "
                 f"{int(df.unconverged.sum())} | {int(df.events.sum())} |")
    return "\n".join(lines)
