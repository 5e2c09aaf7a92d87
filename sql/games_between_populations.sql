-- How the games of each run split between and within the sub-populations: games with
-- speaker and hearer committed to the same source, to different sources, or with at
-- least one of them uncommitted; and the share of games played inside the nest.
-- Optional filter: -p run_id=... (use '%' for every run).
SELECT g.run_id, r.game, r.p_sigma, r.p_s, r."class",
       count(*) AS games,
       count(*) FILTER (WHERE g.speaker_state = g.hearer_state AND g.speaker_state <> 'U')
           AS within,
       count(*) FILTER (WHERE g.speaker_state <> g.hearer_state AND g.speaker_state <> 'U'
                        AND g.hearer_state <> 'U') AS between,
       count(*) FILTER (WHERE g.speaker_state = 'U' OR g.hearer_state = 'U') AS with_uncommitted,
       round(avg((g.speaker_in_nest AND g.hearer_in_nest)::INT), 3) AS share_in_nest
FROM games g JOIN runs r USING (run_id)
WHERE g.run_id LIKE CAST($run_id AS VARCHAR)
GROUP BY ALL
ORDER BY r.game, r.p_sigma, r.p_s, g.run_id;
