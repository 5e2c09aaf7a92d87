-- docs/model.md §4 calibration table: per condition and time, mean P_O / P_X / P_U, how many
-- runs are split (P_X / (P_O + P_X) >= 0.2) or at consensus (P_O = N), and the median
-- time at which P_O first reaches 96 % of N (48 of the paper's 50 robots), over every
-- run: a run that never reaches it counts as censored at its end (censored_96pct says how
-- many), which is the Kaplan-Meier median when the censored runs share one t_max; NULL
-- when half the runs or more never reach it.
-- Parameters: $times, e.g. -p "times=[2000, 6000, 12000]".
WITH snap AS (
    SELECT r.p_rho, r.p_sigma, r.run_id, r.n_robots, s.t,
           greatest(s.n_a, s.n_b) AS p_o, least(s.n_a, s.n_b) AS p_x, s.n_u AS p_u
    FROM snapshots s JOIN runs r USING (run_id)
    WHERE r.status = 'ok' AND r.game_kind = 'none' AND r.locked = 'none'
),
reach AS (
    SELECT p_rho, p_sigma, run_id, min(t) FILTER (WHERE p_o >= 0.96 * n_robots) AS t96
    FROM snap GROUP BY ALL
)
SELECT s.p_rho, s.p_sigma, s.t,
       count(*) AS runs,
       round(avg(p_o), 1) AS p_o, round(avg(p_x), 1) AS p_x, round(avg(p_u), 1) AS p_u,
       count(*) FILTER (WHERE p_x >= 0.2 * (p_o + p_x) AND p_o + p_x > 0) AS split,
       count(*) FILTER (WHERE p_o = n_robots) AS consensus,
       any_value(m.median_t_96pct) AS median_t_96pct,
       any_value(m.censored_96pct) AS censored_96pct
FROM snap s
JOIN (SELECT p_rho, p_sigma,
             CASE WHEN count(t96) * 2 > count(*)
                  THEN quantile_disc(coalesce(t96, 'inf'::DOUBLE), 0.5) END AS median_t_96pct,
             count(*) - count(t96) AS censored_96pct
      FROM reach GROUP BY ALL) m USING (p_rho, p_sigma)
WHERE list_contains($times, s.t)
GROUP BY s.p_rho, s.p_sigma, s.t
ORDER BY s.p_sigma DESC, s.t;
