-- Figs. xChange and S4: per time window, the rate (per second) of games played within a
-- committed sub-population (speaker and hearer committed to the same source), between the
-- two (committed to different sources), and of robots moving from one committed
-- population to the other (committed again, to the other source, after a
-- cross-inhibition). Rates are pooled over the runs of each condition: events in the
-- window over the time the runs spent in it (runs stop at convergence, so late windows
-- hold fewer runs; `runs` says how many).
-- Parameters: $window, the window width in seconds (e.g. -p window=250).
WITH cond AS (
    SELECT run_id, game, p_sigma, p_s, t_end, t_warmup
    FROM runs WHERE status = 'ok' AND game_kind = 'naming'
),
grid AS (
    SELECT DISTINCT c.game, c.p_sigma, c.p_s, w.t
    FROM cond c, LATERAL (SELECT unnest(range(0, CAST(ceil(c.t_end / $window) AS BIGINT)))
                          * $window AS t) w
),
exposure AS (  -- seconds the runs of a condition spent in each window
    SELECT g.game, g.p_sigma, g.p_s, g.t,
           sum(greatest(least(c.t_end, g.t + $window) - g.t, 0)) AS seconds,
           count(*) FILTER (WHERE c.t_end > g.t) AS runs
    FROM grid g JOIN cond c USING (game, p_sigma, p_s)
    GROUP BY ALL
),
played AS (
    SELECT c.game, c.p_sigma, c.p_s, floor(g.t / $window) * $window AS t,
           CASE WHEN g.speaker_state = g.hearer_state THEN 'within' ELSE 'between' END AS kind
    FROM games g JOIN cond c USING (run_id)
    WHERE g.speaker_state <> 'U' AND g.hearer_state <> 'U'
),
committed AS (
    SELECT run_id, robot, t, new_state,
           lag(new_state) OVER (PARTITION BY run_id, robot ORDER BY t) AS previous
    FROM commitment_events WHERE new_state <> 'U'
),
moves AS (
    SELECT c.game, c.p_sigma, c.p_s, floor(m.t / $window) * $window AS t, 'moves' AS kind
    FROM committed m JOIN cond c USING (run_id)
    WHERE m.previous IS NOT NULL AND m.previous <> m.new_state
),
events AS (
    SELECT game, p_sigma, p_s, t, kind, count(*) AS n
    FROM (SELECT * FROM played UNION ALL SELECT * FROM moves)
    GROUP BY ALL
)
SELECT x.game, x.p_sigma, x.p_s, x.t, k.kind, x.runs,
       coalesce(e.n, 0) / x.seconds AS rate
FROM exposure x
CROSS JOIN (VALUES ('within'), ('between'), ('moves')) AS k(kind)
LEFT JOIN events e ON e.game = x.game AND e.p_sigma = x.p_sigma AND e.p_s = x.p_s
                  AND e.t = x.t AND e.kind = k.kind
WHERE x.seconds > 0
ORDER BY x.game, x.p_sigma, x.p_s, k.kind, x.t;
