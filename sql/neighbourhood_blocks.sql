-- The neighbourhood distributions of sql/neighbourhood.sql per locked-population run and
-- time block: the window [$t_from, $t_to] cut into $blocks equal blocks, and in each the
-- share of (robot, time) with exactly n neighbours within d_comm, in all ('all'), of the
-- own population ('same') and of the other one ('other'). Time-weighted and exact, as in
-- neighbourhood.sql; the block edges are extra steps of every robot's count, so that each
-- constant stretch lies in one block. The claims of docs/model.md §13.3 use the blocks as
-- their units (analysis/claims.py).
-- Parameters: $t_from, $t_to (s), $blocks (e.g. 10).
WITH win AS (
    SELECT CAST($t_from AS DOUBLE) AS t_from, CAST($t_to AS DOUBLE) AS t_to,
           CAST($blocks AS BIGINT) AS blocks,
           (CAST($t_to AS DOUBLE) - CAST($t_from AS DOUBLE)) / CAST($blocks AS BIGINT) AS width
),
runs_in AS (
    SELECT run_id, locked, locked_p, visit, n_robots,
           row_number() OVER (ORDER BY run_id) AS rk  -- (a run's number, to sort on)
    FROM runs WHERE status = 'ok' AND record_contacts AND locked <> 'none'
),
clipped AS (
    SELECT rk, c.robot_i, c.robot_j, (c.state_i = c.state_j)::INT AS same,
           greatest(c.t_start, w.t_from) AS t0, least(c.t_end, w.t_to) AS t1
    FROM contacts c JOIN runs_in USING (run_id), win w
    WHERE c.t_end > w.t_from AND c.t_start < w.t_to
),
steps AS (  -- +1 at a contact's start, -1 at its end, for both of its robots
    SELECT rk, robot_i AS robot, t0 AS t, 1 AS d_all, same AS d_same FROM clipped
    UNION ALL SELECT rk, robot_j, t0, 1, same FROM clipped
    UNION ALL SELECT rk, robot_i, t1, -1, -same FROM clipped
    UNION ALL SELECT rk, robot_j, t1, -1, -same FROM clipped
    UNION ALL  -- every block edge, so that time without neighbours counts too
    SELECT r.rk, rb.robot, w.t_from + k.k * w.width, 0, 0
    FROM runs_in r, win w,
         LATERAL (SELECT unnest(range(r.n_robots)) AS robot) rb,
         LATERAL (SELECT unnest(range(w.blocks + 1)) AS k) k
),
counts AS (  -- one ordering of all steps (robot after robot), as neighbourhood.sql
    SELECT rk, t,
           sum(d_all) OVER w AS n_all,
           sum(d_same) OVER w AS n_same,
           lead(t) OVER w - t AS duration
    FROM steps
    WINDOW w AS (ORDER BY rk, robot, t, d_all
                 ROWS BETWEEN UNBOUNDED PRECEDING AND CURRENT ROW)
),
per_kind AS (
    SELECT c.rk, n_all, n_same, duration,
           least(CAST(floor((c.t - w.t_from) / w.width + 1e-9) AS BIGINT), w.blocks - 1) AS block
    FROM counts c, win w WHERE duration > 0
),
hist AS (
    SELECT rk, block, 'all' AS kind, n_all AS n, sum(duration) AS d
    FROM per_kind GROUP BY ALL
    UNION ALL SELECT rk, block, 'same', n_same, sum(duration) FROM per_kind GROUP BY ALL
    UNION ALL SELECT rk, block, 'other', n_all - n_same, sum(duration)
    FROM per_kind GROUP BY ALL
)
SELECT r.run_id, r.locked, r.locked_p, r.visit, h.block, h.kind, h.n,
       h.d / (r.n_robots * w.width) AS probability
FROM hist h JOIN runs_in r USING (rk), win w
ORDER BY r.run_id, h.block, h.kind, h.n;
