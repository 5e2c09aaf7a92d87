-- One line per experiment condition: runs, failures, end-state populations, consensus,
-- and for the naming games convergence and the classes of the last two words.
-- P_O / P_X: the larger / smaller committed population at t_end (docs/model.md §4).
-- Usage: abm summary DB   (or: abm query DB sql/summary.sql)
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
    round(median(t_conv), 0) AS median_t_conv,
    CASE WHEN bool_or(game_kind <> 'none') THEN
        printf('%g/%g/%g/%g', sum(w_oo), sum(w_ox), sum(w_xo), sum(w_xx)) END AS "OO/OX/XO/XX",
    round(avg(wall_s), 3) AS wall_s_per_run
FROM runs
GROUP BY ALL
ORDER BY experiment, game, p_sigma DESC, p_s;
