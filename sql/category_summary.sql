-- Fig. catBox in one table: per experiment, matching rule, r0 and P_s, how many runs
-- converged (categories, words), the median convergence times over every run (a run that
-- did not converge counts as censored at t_max: the Kaplan-Meier median when the runs
-- share one t_max; NULL when half the runs or more did not converge; runs - converged are
-- censored), the mean final position error and radius, and the radius relative to r0.
SELECT experiment, category_match, r0, p_s,
       count(*) AS runs,
       count(t_cat_conv) AS cat_converged,
       count(t_word_conv) AS word_converged,
       CASE WHEN count(t_cat_conv) * 2 > count(*)
            THEN quantile_disc(coalesce(t_cat_conv, 'inf'::DOUBLE), 0.5) END AS median_t_cat,
       CASE WHEN count(t_word_conv) * 2 > count(*)
            THEN quantile_disc(coalesce(t_word_conv, 'inf'::DOUBLE), 0.5) END AS median_t_word,
       round(avg(final_position_error), 3) AS position_error,
       round(avg(final_radius), 3) AS radius,
       round(avg(final_radius) / r0, 2) AS radius_over_r0
FROM runs
WHERE status = 'ok' AND game_kind = 'category'
GROUP BY experiment, category_match, r0, p_s
ORDER BY experiment, category_match, r0, p_s;
