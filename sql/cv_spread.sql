-- Figs. cvSpread and S2: the class of the last two words against the split of the swarm at
-- convergence, P_X / (P_O + P_X), in bins of 0.1 (P_X <= P_O, so the last bin is
-- [0.4, 0.5]). Runs with nobody committed at t* have no split and are left out.
SELECT
    game,
    p_sigma,
    p_s,
    least(floor(split_at_conv * 10) / 10, 0.4) AS split_bin,
    count(*) AS runs,
    sum(w_oo) AS oo,
    sum(w_ox) AS ox,
    sum(w_xo) AS xo,
    sum(w_xx) AS xx
FROM runs
WHERE status = 'ok' AND game_kind = 'naming' AND w_e IS NOT NULL
  AND split_at_conv IS NOT NULL
GROUP BY ALL
ORDER BY game, p_sigma, p_s, split_bin;
