-- Figs. disco and S3: the fraction of robots holding a word over time, by the origin of
-- their first word: created (Cr) or received (Re), while uncommitted (Un) or committed
-- (Co). Averaged over the runs of each condition; a run that stopped at convergence keeps
-- its final counts (every robot holds a word by then).
-- Parameters: $step, the time grid in seconds (e.g. -p step=50); $t_max, its end.
WITH grid AS (
    SELECT unnest(range(0, CAST($t_max AS BIGINT) + 1, CAST($step AS BIGINT)))::DOUBLE AS t
),
conditions AS (
    SELECT game, p_sigma, p_s, count(*) AS runs, any_value(n_robots) AS n_robots
    FROM runs
    WHERE status = 'ok' AND game_kind = 'naming'
    GROUP BY ALL
),
fw AS (
    SELECT r.game, r.p_sigma, r.p_s, f.t, f.origin || '-' || f.state AS origin
    FROM first_words f JOIN runs r USING (run_id)
    WHERE r.status = 'ok'
)
SELECT g.t, c.game, c.p_sigma, c.p_s, o.origin,
       count(fw.t) / any_value(c.runs * c.n_robots) AS fraction
FROM grid g
CROSS JOIN conditions c
CROSS JOIN (VALUES ('Cr-Un'), ('Cr-Co'), ('Re-Un'), ('Re-Co')) AS o(origin)
LEFT JOIN fw ON fw.game = c.game AND fw.p_sigma = c.p_sigma AND fw.p_s = c.p_s
            AND fw.origin = o.origin AND fw.t <= g.t
GROUP BY ALL
ORDER BY c.game, c.p_sigma, c.p_s, o.origin, g.t;
