-- The observables of docs/model.md §6 over time, per naming-game condition (game, P_sigma,
-- P_s), from the snapshots: on a grid of $step seconds, the mean |P_M| (committed robots
-- knowing a word of their own source) and |P_S| (knowing one of the other source), the
-- share of runs polarised (P_S empty), and the shares matching (W_X empty, W_O not) and
-- complete (|W_O| = |W_X| = 1) over the runs where the selected source is defined
-- (P_A != P_B; `defined` says how many). A run that stopped at convergence keeps its last
-- snapshot from then on (ASOF join), as the figures' queries do.
-- Parameters: $step, the time grid in seconds (e.g. -p step=500).
WITH nr AS (
    SELECT run_id, game, p_sigma, p_s, t_max
    FROM runs WHERE status = 'ok' AND game_kind = 'naming'
),
grid AS (
    SELECT n.run_id, n.game, n.p_sigma, n.p_s,
           unnest(range(0, CAST(n.t_max AS BIGINT) + 1, CAST($step AS BIGINT)))::DOUBLE AS t
    FROM nr n
),
snap AS (
    SELECT s.run_id, s.t, s.n_pm, s.n_ps, s.polarised, s.matching, s.complete
    FROM snapshots s JOIN nr USING (run_id)
)
SELECT g.game, g.p_sigma, g.p_s, g.t,
       count(*) AS runs,
       avg(s.n_pm) AS mean_pm,
       avg(s.n_ps) AS mean_ps,
       avg(s.polarised::INT) AS share_polarised,
       count(s.matching) AS defined,
       avg(s.matching::INT) AS share_matching,
       avg(s.complete::INT) AS share_complete
FROM grid g
ASOF JOIN snap s ON g.run_id = s.run_id AND s.t <= g.t
GROUP BY ALL
ORDER BY g.game, g.p_sigma, g.p_s, g.t;
