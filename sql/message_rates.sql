-- Recruitment and cross-inhibition per condition, from every nest message read
-- (docs/model.md §4.7; the messages table). For each condition: messages read per
-- robot-second after warm-up, and the share of chances taken, with 95 % Wilson intervals:
-- p_recruited estimates P_rho (uncommitted reader, committed sender), p_inhibited
-- estimates P_sigma (reader and sender committed to different sources).
WITH runs_ok AS (
    SELECT run_id, experiment, game, interaction, p_read, p_rho, p_sigma,
           n_robots * (t_end - t_warmup) AS robot_s
    FROM runs
    WHERE status = 'ok' AND locked = 'none'
), per_run AS (
    SELECT run_id,
           count(*) AS reads,
           count(*) FILTER (reader_state = 'U' AND sender_state <> 'U') AS recruit_chances,
           count(*) FILTER (outcome = 'recruited') AS recruited,
           count(*) FILTER (reader_state <> 'U' AND sender_state <> 'U'
                            AND reader_state <> sender_state) AS inhibit_chances,
           count(*) FILTER (outcome = 'inhibited') AS inhibited
    FROM messages
    GROUP BY run_id
), pooled AS (
    SELECT experiment, game, interaction, p_read, p_rho, p_sigma,
           count(*) AS runs,
           sum(robot_s) AS robot_s,
           coalesce(sum(reads), 0) AS reads,
           coalesce(sum(recruit_chances), 0) AS recruit_chances,
           coalesce(sum(recruited), 0) AS recruited,
           coalesce(sum(inhibit_chances), 0) AS inhibit_chances,
           coalesce(sum(inhibited), 0) AS inhibited
    FROM runs_ok LEFT JOIN per_run USING (run_id)
    GROUP BY ALL
), wilson AS (
    SELECT *,
           recruited / nullif(recruit_chances, 0) AS p_recruited,
           inhibited / nullif(inhibit_chances, 0) AS p_inhibited,
           1.959964 AS z
    FROM pooled
)
SELECT experiment, game, interaction, p_read, p_rho, p_sigma, runs, reads,
       reads / robot_s AS reads_per_robot_s,
       recruited / robot_s AS recruitments_per_robot_s,
       inhibited / robot_s AS inhibitions_per_robot_s,
       recruit_chances, recruited, p_recruited,
       (p_recruited + z * z / (2 * recruit_chances)
        - z * sqrt(p_recruited * (1 - p_recruited) / recruit_chances
                   + z * z / (4 * recruit_chances * recruit_chances)))
           / (1 + z * z / recruit_chances) AS p_recruited_lo,
       (p_recruited + z * z / (2 * recruit_chances)
        + z * sqrt(p_recruited * (1 - p_recruited) / recruit_chances
                   + z * z / (4 * recruit_chances * recruit_chances)))
           / (1 + z * z / recruit_chances) AS p_recruited_hi,
       inhibit_chances, inhibited, p_inhibited,
       (p_inhibited + z * z / (2 * inhibit_chances)
        - z * sqrt(p_inhibited * (1 - p_inhibited) / inhibit_chances
                   + z * z / (4 * inhibit_chances * inhibit_chances)))
           / (1 + z * z / inhibit_chances) AS p_inhibited_lo,
       (p_inhibited + z * z / (2 * inhibit_chances)
        + z * sqrt(p_inhibited * (1 - p_inhibited) / inhibit_chances
                   + z * z / (4 * inhibit_chances * inhibit_chances)))
           / (1 + z * z / inhibit_chances) AS p_inhibited_hi
FROM wilson
ORDER BY experiment, game, interaction, p_read, p_rho, p_sigma;
