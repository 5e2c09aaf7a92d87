-- Fig. neigh: P_Sigma(|N| = n), the share of (robot, time) in which a robot has exactly n
-- neighbours within d_comm: all of them, those of its own population ('same') and those
-- of the other one ('other'), time-weighted and exact: each robot's neighbour count is a
-- step function whose steps are the end points of its contact intervals (a running sum
-- over them, ordered in time). Populations are the commitments at each contact's start,
-- which are fixed in the locked-population experiments (docs/model.md §8).
-- Parameters: $t_from, $t_to, the measurement window (s).
WITH win AS (
    SELECT CAST($t_from AS DOUBLE) AS t_from, CAST($t_to AS DOUBLE) AS t_to
),
runs_in AS (
    SELECT run_id, locked, locked_p, visit, n_robots,
           row_number() OVER (ORDER BY run_id) AS rk  -- (a run's number, to sort on)
    FROM runs WHERE status = 'ok' AND record_contacts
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
    UNION ALL  -- the window's bounds, so that time without neighbours counts too
    SELECT r.rk, rb.robot, b.t, 0, 0
    FROM runs_in r, win w,
         LATERAL (SELECT unnest(range(r.n_robots)) AS robot) rb,
         LATERAL (SELECT unnest([w.t_from, w.t_to]) AS t) b
),
counts AS (
    -- One ordering of all steps, robot after robot, rather than a partition per robot
    -- (half the time): a robot's steps sum to zero, so the running sums start again from
    -- zero at each robot; and the lead from a robot's last step (at t_to) to the next
    -- robot's first (at t_from) goes back in time, so that stretch is dropped.
    SELECT rk,
           sum(d_all) OVER w AS n_all,
           sum(d_same) OVER w AS n_same,
           lead(t) OVER w - t AS duration
    FROM steps
    WINDOW w AS (ORDER BY rk, robot, t, d_all
                 ROWS BETWEEN UNBOUNDED PRECEDING AND CURRENT ROW)
),
per_kind AS (
    SELECT rk, n_all, n_same, duration FROM counts WHERE duration > 0
),
hist AS (
    SELECT rk, 'all' AS kind, n_all AS n, sum(duration) AS d FROM per_kind GROUP BY ALL
    UNION ALL SELECT rk, 'same', n_same, sum(duration) FROM per_kind GROUP BY ALL
    UNION ALL SELECT rk, 'other', n_all - n_same, sum(duration) FROM per_kind GROUP BY ALL
)
SELECT r.locked, r.locked_p, r.visit, h.kind, h.n,
       sum(h.d) / any_value(t.total) AS probability
FROM hist h
JOIN runs_in r USING (rk)
JOIN (SELECT locked, locked_p, visit, sum(n_robots * (SELECT t_to - t_from FROM win)) AS total
      FROM runs_in GROUP BY ALL) t USING (locked, locked_p, visit)
GROUP BY ALL
ORDER BY r.locked, r.locked_p, r.visit, h.kind, h.n;
