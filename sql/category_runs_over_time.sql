-- Per category-game run: distinct words and mean categories per robot on a time grid
-- ($step seconds, from 0 to t_max). A run that stopped at word convergence keeps its last
-- snapshot from then on (ASOF join): sql/category_evolution.sql gives the means of these
-- over the runs of each (r0, P_s). Parameters: $step (e.g. -p step=200).
WITH cat_runs AS (
    SELECT run_id, r0, p_s, t_max FROM runs WHERE status = 'ok' AND game_kind = 'category'
),
grid AS (
    SELECT c.run_id, c.r0, c.p_s,
           unnest(range(0, CAST(c.t_max AS BIGINT) + 1, CAST($step AS BIGINT)))::DOUBLE AS t
    FROM cat_runs c
),
snap AS (
    SELECT s.run_id, s.t, s.n_words, s.n_categories_mean
    FROM snapshots s JOIN cat_runs USING (run_id)
)
SELECT g.run_id, g.r0, g.p_s, g.t, s.n_words AS words, s.n_categories_mean AS categories
FROM grid g
ASOF JOIN snap s ON g.run_id = s.run_id AND s.t <= g.t
ORDER BY g.run_id, g.t;
