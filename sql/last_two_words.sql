-- The last two words of every converged run and its class (docs/model.md §7), computed from the
-- logged tables alone: word_events, words, commitment_events and the convergence instant.
-- abm.games.classification computes the same in the run (runs.w_f, runs.class, ...);
-- tests/test_classification.py checks that both agree.
--   w_f: the word created by t_conv that never went extinct
--   w_e: the last other word to go extinct (ties: most holders at the start of the step,
--        then the random key words.tiebreak)
--   t2:  when the vocabulary became exactly {w_f, w_e}; if it dropped from 3+ words straight
--        to {w_f}, the instant w_e vanished (direct_drop)
--   the selected source at an instant counts every commitment change up to and including it
--   the second letter reads the source selected at t2, or at t_conv for runs made with
--   second_letter_at = 't_conv' (docs/model.md §12.3)
WITH conv AS (
    SELECT run_id, t_conv, coalesce(second_letter_at, 't2') AS second_letter_at
    FROM runs WHERE status = 'ok' AND converged
),
ext AS (
    SELECT e.run_id, e.word, e.t, e.holders_before, w.tiebreak
    FROM word_events e
    JOIN conv c USING (run_id)
    JOIN words w USING (run_id, word)
    WHERE e.event = 'extinct' AND e.t <= c.t_conv
),
final AS (
    SELECT e.run_id, e.word AS w_f
    FROM word_events e
    JOIN conv c USING (run_id)
    WHERE e.event = 'created' AND e.t <= c.t_conv
      AND NOT EXISTS (SELECT 1 FROM ext x WHERE x.run_id = e.run_id AND x.word = e.word)
),
last_ext AS (
    SELECT run_id, word AS w_e, t AS t_e
    FROM (
        SELECT *, row_number() OVER (
            PARTITION BY run_id ORDER BY t DESC, holders_before DESC, tiebreak DESC) AS rank
        FROM ext
    )
    WHERE rank = 1
),
prior AS (
    SELECT l.run_id, arg_max(e.vocab_size, e.seq) AS size_before, arg_max(e.t, e.seq) AS t_before
    FROM last_ext l
    JOIN word_events e ON e.run_id = l.run_id AND e.t < l.t_e
    GROUP BY l.run_id
),
pairs AS (
    SELECT c.run_id, c.t_conv, c.second_letter_at, f.w_f, wf.source AS w_f_source, l.w_e,
           we.source AS w_e_source,
           CASE WHEN p.size_before = 2 THEN p.t_before ELSE l.t_e END AS t2,
           CASE WHEN l.w_e IS NULL THEN NULL ELSE coalesce(p.size_before, 0) <> 2 END
               AS direct_drop
    FROM conv c
    JOIN final f USING (run_id)
    JOIN words wf ON wf.run_id = c.run_id AND wf.word = f.w_f
    LEFT JOIN last_ext l USING (run_id)
    LEFT JOIN words we ON we.run_id = c.run_id AND we.word = l.w_e
    LEFT JOIN prior p USING (run_id)
),
counts AS (
    SELECT p.run_id,
           sum(CASE WHEN e.t <= p.t_conv THEN (e.new_state = 'A')::INT - (e.old_state = 'A')::INT
                    ELSE 0 END) AS a_conv,
           sum(CASE WHEN e.t <= p.t_conv THEN (e.new_state = 'B')::INT - (e.old_state = 'B')::INT
                    ELSE 0 END) AS b_conv,
           sum(CASE WHEN e.t <= p.t2 THEN (e.new_state = 'A')::INT - (e.old_state = 'A')::INT
                    ELSE 0 END) AS a_t2,
           sum(CASE WHEN e.t <= p.t2 THEN (e.new_state = 'B')::INT - (e.old_state = 'B')::INT
                    ELSE 0 END) AS b_t2
    FROM pairs p
    LEFT JOIN commitment_events e USING (run_id)
    GROUP BY p.run_id
),
selected AS (
    SELECT p.*,
           CASE WHEN coalesce(a_conv, 0) > coalesce(b_conv, 0) THEN 'A'
                WHEN coalesce(b_conv, 0) > coalesce(a_conv, 0) THEN 'B' ELSE 'tie' END
               AS selected_at_conv,
           CASE WHEN p.w_e IS NULL THEN NULL
                WHEN coalesce(a_t2, 0) > coalesce(b_t2, 0) THEN 'A'
                WHEN coalesce(b_t2, 0) > coalesce(a_t2, 0) THEN 'B' ELSE 'tie' END
               AS selected_at_t2
    FROM pairs p JOIN counts USING (run_id)
),
second AS (
    SELECT *,
           CASE WHEN second_letter_at = 't_conv' THEN selected_at_conv ELSE selected_at_t2 END
               AS selected_second
    FROM selected
),
letters AS (
    SELECT *,
           CASE WHEN selected_at_conv = 'tie' THEN 0.5
                ELSE (w_f_source = selected_at_conv)::DOUBLE END AS p1,
           CASE WHEN selected_second = 'tie' THEN 0.5
                ELSE (w_e_source = selected_second)::DOUBLE END AS p2,
           selected_at_conv = 'tie' AND selected_second = 'tie' AS both_tied
    FROM second
)
SELECT run_id, t_conv, w_f, w_e, w_f_source, w_e_source, t2, direct_drop,
       selected_at_conv, selected_at_t2,
       CASE WHEN both_tied THEN CASE WHEN w_f_source = w_e_source THEN 0.5 ELSE 0.0 END
            ELSE p1 * p2 END AS w_oo,
       CASE WHEN both_tied THEN CASE WHEN w_f_source = w_e_source THEN 0.0 ELSE 0.5 END
            ELSE p1 * (1 - p2) END AS w_ox,
       CASE WHEN both_tied THEN CASE WHEN w_f_source = w_e_source THEN 0.0 ELSE 0.5 END
            ELSE (1 - p1) * p2 END AS w_xo,
       CASE WHEN both_tied THEN CASE WHEN w_f_source = w_e_source THEN 0.5 ELSE 0.0 END
            ELSE (1 - p1) * (1 - p2) END AS w_xx
FROM letters
ORDER BY run_id;
