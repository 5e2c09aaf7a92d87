-- The proximity edges of one run, aggregated per pair: number of contacts, total time in
-- contact, and how much of it both robots spent inside the nest (at contact start).
-- Parameter: -p run_id=...
SELECT robot_i, robot_j, count(*) AS contacts,
       round(sum(t_end - t_start), 2) AS seconds,
       round(sum(t_end - t_start) FILTER (WHERE in_nest_i AND in_nest_j), 2) AS seconds_in_nest,
       mode(state_i) AS usual_state_i, mode(state_j) AS usual_state_j
FROM contacts
WHERE run_id = CAST($run_id AS VARCHAR)  -- a string even when the id is all digits
GROUP BY ALL
ORDER BY seconds DESC;
