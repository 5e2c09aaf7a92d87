-- Fig. nss_end: percentage of robots committed to A and to B at chosen times, per run,
-- for foraging-only runs (game_kind = 'none'), with the run's condition.
-- Parameters: $times, a list of snapshot times in seconds, e.g. -p "times=[2000, 12000]".
SELECT
    r.run_id,
    r.experiment,
    r.seed,
    r.p_rho,
    r.p_sigma,
    s.t,
    100.0 * s.n_a / r.n_robots AS pct_a,
    100.0 * s.n_b / r.n_robots AS pct_b,
    100.0 * s.n_u / r.n_robots AS pct_u
FROM snapshots AS s
JOIN runs AS r USING (run_id)
WHERE r.status = 'ok'
  AND r.game_kind = 'none' AND r.locked = 'none'
  AND list_contains($times, s.t)
ORDER BY r.p_sigma DESC, r.p_rho, s.t, r.seed;
