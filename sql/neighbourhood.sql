-- Fig. neigh: P_Sigma(|N| = n), the share of (robot, time) in which a robot has exactly n
-- neighbours within d_comm: all of them, those of its own population ('same') and those
-- of the other one ('other'), time-weighted and exact: each robot's neighbour count is a
-- step function whose steps are the end points of its contact intervals (a running sum
-- over them, ordered in time). Populations are the commitments at each contact's start,
-- which are fixed in the locked-population experiments (MODEL.md 8).
-- Parameters: $t_from, $t_to, the measurement window (s).
WITH win AS (
    SELECT CAST($t_from AS DOUBLE) AS t_from, CAST($t_to AS DOUBLE) AS t_to
),
runs_in AS (
    SELECT r.run_id, r.locked, r.locked_p, r.visit, r.n_robots
    FROM runs r
    WHERE r.status = 'ok' AND r.record_contacts
),
ends AS (  -- every contact clipped to the window, seen from both of its robots
    SELECT c.run_id, robot, c.state_i = c.state_j AS same,
           greatest(c.t_start, w.t_from) AS t0, least(c.t_end, w.t_to) AS t1
    FROM contacts c, win w,
         (SELECT 1 AS side UNION ALL SELECT 2) s,
         LATERAL (SELECT CASE WHEN s.side = 1 THEN c.robot_i ELSE c.robot_j END AS robot)
    WHERE c.t_end > w.t_from AND c.t_start < w.t_to
),
steps AS (  -- +1 at a contact's start, -1 at its end, 0 at the window's bounds
    SELECT run_id, robot, t0 AS t, 1 AS d_all, same::INT AS d_same, (NOT same)::INT AS d_other
    FROM ends
    UNION ALL
    SELECT run_id, robot, t1, -1, -(same::INT), -((NOT same)::INT) FROM ends
    UNION ALL
    SELECT r.run_id, rb.robot, b.t, 0, 0, 0
    FROM runs_in r, win w,
         LATERAL (SELECT unnest(range(r.n_robots)) AS robot) rb,
         LATERAL (SELECT unnest([w.t_from, w.t_to]) AS t) b
),
counts AS (
    SELECT run_id, robot, t,
           sum(d_all) OVER running AS n_all,
           sum(d_same) OVER running AS n_same,
           sum(d_other) OVER running AS n_other,
           lead(t) OVER (PARTITION BY run_id, robot ORDER BY t, d_all) - t AS duration
    FROM steps
    WINDOW running AS (PARTITION BY run_id, robot ORDER BY t, d_all
                       ROWS BETWEEN UNBOUNDED PRECEDING AND CURRENT ROW)
),
per_kind AS (
    SELECT run_id, 'all' AS kind, n_all AS n, duration FROM counts WHERE duration > 0
    UNION ALL SELECT run_id, 'same', n_same, duration FROM counts WHERE duration > 0
    UNION ALL SELECT run_id, 'other', n_other, duration FROM counts WHERE duration > 0
)
SELECT r.locked, r.locked_p, r.visit, k.kind, k.n,
       sum(k.duration) / any_value(t.total) AS probability
FROM per_kind k
JOIN runs_in r USING (run_id)
JOIN (SELECT locked, locked_p, visit, sum(n_robots * (SELECT t_to - t_from FROM win)) AS total
      FROM runs_in GROUP BY ALL) t USING (locked, locked_p, visit)
GROUP BY ALL
ORDER BY r.locked, r.locked_p, r.visit, k.kind, k.n;
