-- Figs. cv and S1: how often the last two words fall in each class, per condition.
-- Class counts are sums of the class weights (a run split by the tie rules counts half in
-- two classes). Unconverged runs, and runs in which only one word was ever created, have
-- no class: they are counted apart.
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
    round(median(t_conv), 0) AS median_t_conv
FROM runs
WHERE status = 'ok' AND game_kind = 'naming'
GROUP BY ALL
ORDER BY game, p_sigma, p_s;
