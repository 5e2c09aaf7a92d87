-- Figs. cv and S1: how often the last two words fall in each class, per condition.
-- Class counts are sums of the class weights (a run split by the tie rules counts half in
-- two classes). Unconverged runs, and runs in which only one word was ever created, have
-- no class: they are counted apart. median_t_conv is the median convergence time over every
-- run, an unconverged run counting as censored at t_max (`censored` says how many; this is
-- the Kaplan-Meier median when they share one t_max), NULL when half the runs or more did
-- not converge.
SELECT
    game,
    p_rho,
    p_sigma,
    p_s,
    count(*) AS runs,
    count(*) FILTER (WHERE converged) AS converged,
    count(*) FILTER (WHERE converged AND w_e IS NULL) AS single_word,
    count(*) FILTER (WHERE direct_drop) AS direct_drops,
    coalesce(sum(w_oo), 0) AS oo,
    coalesce(sum(w_ox), 0) AS ox,
    coalesce(sum(w_xo), 0) AS xo,
    coalesce(sum(w_xx), 0) AS xx,
    count(*) FILTER (WHERE NOT coalesce(converged, false)) AS censored,
    CASE WHEN count(*) FILTER (WHERE converged) * 2 > count(*) THEN
        round(quantile_disc(CASE WHEN converged THEN t_conv ELSE 'inf'::DOUBLE END, 0.5), 0)
    END AS median_t_conv
FROM runs
WHERE status = 'ok' AND game_kind = 'naming'
GROUP BY ALL
ORDER BY game, p_sigma, p_s;
