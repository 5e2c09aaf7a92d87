-- Fig. catBox: per category-game run, the category and word convergence times (NULL when
-- the run did not converge by t_max), and the mean position error |prototype - source
-- centre| and mean radius of the categories at the end of the run.
SELECT run_id, seed, r0, p_s, t_max, t_cat_conv, t_word_conv, final_position_error,
       final_radius, n_words_created, t_end
FROM runs
WHERE status = 'ok' AND game_kind = 'category'
ORDER BY r0, p_s, seed;
