-- One line per experiment condition: runs, failures, end-state populations, consensus,
-- and for the language games convergence and the classes of the last two words.
-- P_O / P_X: the larger / smaller committed population at t_end (docs/model.md §4).
-- median_t_conv is over every finished run, an unconverged one counting as censored at
-- t_max (`censored` of them; the Kaplan-Meier median when they share one t_max), NULL when
-- half the runs or more did not converge. `abm summary DB` prints these with 95 %
-- intervals; `abm query DB summary.sql` gives the plain numbers.
SELECT
    experiment,
    game,
    p_sigma,
    CASE WHEN game_kind = 'none' THEN NULL ELSE p_s END AS p_s,
    count(*) FILTER (WHERE status = 'ok') AS runs,
    count(*) FILTER (WHERE status <> 'ok') AS failed,
    round(avg(greatest(n_a_end, n_b_end)), 1) AS p_o_end,
    round(avg(least(n_a_end, n_b_end)), 1) AS p_x_end,
    round(avg(n_u_end), 1) AS p_u_end,
    count(*) FILTER (WHERE greatest(n_a_end, n_b_end) = n_robots) AS consensus,
    count(*) FILTER (
        WHERE least(n_a_end, n_b_end) >= 0.2 * (n_a_end + n_b_end)
    ) AS split,
    count(*) FILTER (WHERE converged) AS converged,
    count(*) FILTER (WHERE status = 'ok' AND game_kind <> 'none'
                     AND NOT coalesce(converged, false)) AS censored,
    CASE WHEN bool_or(game_kind <> 'none')
              AND count(*) FILTER (WHERE converged) * 2 > count(*) FILTER (WHERE status = 'ok')
         THEN round(quantile_disc(CASE WHEN converged THEN t_conv ELSE 'inf'::DOUBLE END, 0.5)
                    FILTER (WHERE status = 'ok'), 0) END AS median_t_conv,
    count(*) FILTER (WHERE converged AND w_e IS NOT NULL) AS classified,
    sum(w_oo) AS oo, sum(w_ox) AS ox, sum(w_xo) AS xo, sum(w_xx) AS xx,
    round(avg(wall_s), 3) AS wall_s_per_run
FROM runs
GROUP BY ALL
ORDER BY experiment, game, p_sigma DESC, p_s;
