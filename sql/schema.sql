-- The store's tables, defined once. abm.records writes exactly these columns (a test
-- checks), each run inside one transaction: a run is in the database whole or not at all.
-- Times in seconds, positions in metres, headings in radians.
-- Commitment states: 'U' uncommitted, 'A' / 'B' committed to source A / B.
-- Areas: 'nest', 'A', 'B', or NULL outside all three.

-- One row per run: identity, outcome, and every configuration key (docs/model.md symbols).
CREATE TABLE IF NOT EXISTS runs (
    run_id VARCHAR PRIMARY KEY,     -- hash of (experiment, resolved config, seed)
    experiment VARCHAR NOT NULL,
    seed BIGINT NOT NULL,
    status VARCHAR NOT NULL,        -- 'ok' or 'failed'
    error VARCHAR,                  -- the exception text of a failed run
    code_version VARCHAR,           -- fingerprint of the engine's syntax trees that made the run
    python_version VARCHAR,         -- provenance: the Python that made the run,
    packages VARCHAR,               -- the versions of the packages that shape results (JSON),
    started_at TIMESTAMP,           -- when the simulation started (UTC)
    host VARCHAR,                   -- and on which machine
    swept VARCHAR,                  -- comma-separated keys the experiment's grid sweeps
    t_end DOUBLE,                   -- simulated time at which the run stopped
    wall_s DOUBLE,                  -- wall-clock seconds of the simulation
    n_events BIGINT,                -- SimPy events processed
    n_a_end INTEGER,                -- |P_A|, |P_B|, |P_U| at t_end
    n_b_end INTEGER,
    n_u_end INTEGER,
    game_kind VARCHAR,              -- what kind of game the run played: none | naming | category
    -- language game (docs/model.md §7); NULL for game none
    n_words_created INTEGER,
    converged BOOLEAN,              -- every inventory the same single word before t_max
    t_conv DOUBLE,                  -- t*, the convergence instant
    w_f BIGINT,                     -- the final word
    w_e BIGINT,                     -- the last other word to become extinct
    w_f_source VARCHAR,             -- A | B, the source each word is associated with
    w_e_source VARCHAR,
    t2 DOUBLE,                      -- start of the final two-word period
    direct_drop BOOLEAN,            -- no final two-word period: t2 = extinction of w_e
    selected_at_conv VARCHAR,       -- selected source at t_conv: A | B | tie
    selected_at_t2 VARCHAR,         -- selected source at t2: A | B | tie
    "class" VARCHAR,                -- OO | OX | XO | XX, 'tie' when split by the tie rules
    w_oo DOUBLE,                    -- class weights (1 for the class, halves under ties)
    w_ox DOUBLE,
    w_xo DOUBLE,
    w_xx DOUBLE,
    w_oo_t_conv DOUBLE,             -- the class weights with both letters read at t_conv
    w_ox_t_conv DOUBLE,             -- (option second_letter_at: t_conv); w_oo..w_xx and
    w_xo_t_conv DOUBLE,             -- "class" follow the run's second_letter_at
    w_xx_t_conv DOUBLE,
    split_at_conv DOUBLE,           -- P_X / (P_O + P_X) at t_conv
    -- category game (docs/model.md §9); converged and t_conv are the word convergence
    t_cat_conv DOUBLE,              -- first instant every robot holds one category per source
    t_word_conv DOUBLE,             -- ... and every category one word, one word per source
    final_position_error DOUBLE,    -- mean |prototype - associated source centre| at t_end
    final_radius DOUBLE,            -- mean category radius at t_end
    config_json VARCHAR,            -- the resolved configuration as JSON
    -- configuration keys (configs/defaults.yaml)
    n_robots INTEGER,
    area_radius DOUBLE,
    source_distance DOUBLE,
    v DOUBLE,
    wheel_base DOUBLE,
    body_radius DOUBLE,
    d_comm DOUBLE,
    tau_c DOUBLE,
    start_square DOUBLE,
    arena_scale VARCHAR,
    t_max DOUBLE,
    t_warmup DOUBLE,
    crw_rho DOUBLE,
    crw_sigma DOUBLE,
    crw_alpha DOUBLE,
    p_return DOUBLE,
    p_rho DOUBLE,
    p_sigma DOUBLE,
    p_alpha DOUBLE,
    interaction VARCHAR,
    p_read DOUBLE,
    visit VARCHAR,
    nest_dwell_s DOUBLE,
    sender_anywhere BOOLEAN,
    avoidance BOOLEAN,
    avoid_gap DOUBLE,
    avoid_straight_s DOUBLE,
    avoid_visit VARCHAR,
    behaviour VARCHAR,
    game VARCHAR,
    p_s DOUBLE,
    hear_while_speaking BOOLEAN,
    uncommitted_play VARCHAR,
    second_letter_at VARCHAR,
    speaker_choice VARCHAR,
    speaker_exponent DOUBLE,
    frequency_decay DOUBLE,
    quorum DOUBLE,
    quorum_window INTEGER,
    stop_at_convergence BOOLEAN,
    r0 DOUBLE,
    category_match VARCHAR,
    sources VARCHAR,                -- JSON [[x, y, radius], ...]; NULL: the paper's two
    source_capacity DOUBLE,
    source_regrowth DOUBLE,
    source_events VARCHAR,          -- JSON list of events; NULL: none
    message_loss DOUBLE,
    area_detection_noise DOUBLE,
    failure_fraction DOUBLE,
    failure_at DOUBLE,
    failure_rate DOUBLE,
    locked VARCHAR,
    locked_p INTEGER,
    snapshot_every_s DOUBLE,
    record_trajectories BOOLEAN,
    record_contacts BOOLEAN
);

-- Every change of commitment (docs/model.md §4).
CREATE TABLE IF NOT EXISTS commitment_events (
    run_id VARCHAR NOT NULL,
    t DOUBLE NOT NULL,
    robot INTEGER NOT NULL,
    old_state VARCHAR NOT NULL,
    new_state VARCHAR NOT NULL,
    cause VARCHAR NOT NULL,         -- discovery | recruitment | cross_inhibition | abandonment
    partner INTEGER                 -- the sender of the message (NULL: none)
);

-- Every nest message read (docs/model.md §4.7): an interaction edge of foraging, whatever
-- its outcome. Recruitment and cross-inhibition events of commitment_events are exactly
-- the rows with outcome recruited / inhibited.
CREATE TABLE IF NOT EXISTS messages (
    run_id VARCHAR NOT NULL,
    t DOUBLE NOT NULL,
    reader INTEGER NOT NULL,
    sender INTEGER NOT NULL,
    reader_state VARCHAR NOT NULL,  -- U | A | B when the message was read
    sender_state VARCHAR NOT NULL,  -- the state the message carries
    reader_in_nest BOOLEAN NOT NULL,
    sender_in_nest BOOLEAN NOT NULL,
    outcome VARCHAR NOT NULL        -- recruited | inhibited | nothing
);

-- Population counts every snapshot_every_s, plus one row at t_end.
-- Language-game columns (docs/model.md §6) are NULL for game none.
CREATE TABLE IF NOT EXISTS snapshots (
    run_id VARCHAR NOT NULL,
    t DOUBLE NOT NULL,
    n_a INTEGER NOT NULL,
    n_b INTEGER NOT NULL,
    n_u INTEGER NOT NULL,
    n_words INTEGER,                -- distinct words present (union of all inventories)
    n_words_a INTEGER,              -- |W_A| present
    n_words_b INTEGER,              -- |W_B| present
    n_pwa INTEGER,                  -- |P_WA|: robots holding a word of W_A
    n_pwb INTEGER,                  -- |P_WB|
    n_pw0 INTEGER,                  -- |P_W0|: robots with an empty inventory
    n_pm INTEGER,                   -- |P_M| = |(P_WA & P_A) | (P_WB & P_B)|
    n_ps INTEGER,                   -- |P_S| = |(P_A & P_WB) | (P_B & P_WA)|
    polarised BOOLEAN,              -- P_S empty
    matching BOOLEAN,               -- W_X empty and W_O not (NULL when P_A = P_B)
    complete BOOLEAN,               -- |W_O| = 1 and |W_X| = 1 (NULL when P_A = P_B)
    -- category game
    n_categories_mean DOUBLE,       -- mean number of categories per robot
    n_categories_max INTEGER,       -- largest number of categories of one robot
    position_error DOUBLE,          -- mean |prototype - associated source centre|
    radius_mean DOUBLE,             -- mean category radius
    -- with more than two sources, or sources that change (docs/model.md §16); else NULL
    n_words_by_source INTEGER[],    -- words present per source (A, B, C, ...)
    n_by_source INTEGER[],          -- committed robots per source
    present_sources BOOLEAN[],      -- whether each source is there
    stock_by_source DOUBLE[],       -- units each source holds (source_capacity set)
    n_failed INTEGER,               -- robots stopped for good (failures configured)
    -- where the robots are (every run): inside the nest, inside any present source
    n_in_nest INTEGER,
    n_in_sources INTEGER
);

-- Every motion segment (record_trajectories on). Position at t in [t0, t1]:
--   straight: (x0, y0) + v (t - t0) (cos heading0, sin heading0)
--   rotate:   (x0, y0), heading0 + (heading1 - heading0) (t - t0) / (t1 - t0)
-- Straight segments are cut at every area crossing, so `area` holds for the whole segment.
CREATE TABLE IF NOT EXISTS segments (
    run_id VARCHAR NOT NULL,
    robot INTEGER NOT NULL,
    t0 DOUBLE NOT NULL,
    t1 DOUBLE NOT NULL,
    x0 DOUBLE NOT NULL,
    y0 DOUBLE NOT NULL,
    heading0 DOUBLE NOT NULL,
    x1 DOUBLE NOT NULL,
    y1 DOUBLE NOT NULL,
    heading1 DOUBLE NOT NULL,
    kind VARCHAR NOT NULL,          -- rotate | straight
    area VARCHAR,                   -- nest | A | B | NULL (outside)
    state VARCHAR NOT NULL          -- the robot's commitment during the segment
);

-- Every played game: an interaction edge of the language game (docs/model.md §5). The hearer
-- chose this message among those it received in the step.
CREATE TABLE IF NOT EXISTS games (
    run_id VARCHAR NOT NULL,
    t DOUBLE NOT NULL,
    speaker INTEGER NOT NULL,
    hearer INTEGER NOT NULL,
    word BIGINT NOT NULL,
    outcome VARCHAR NOT NULL,       -- success (known word: collapse) | failure (word added);
                                    -- category game also: created, merge_success,
                                    -- merge_failure; option quorum (docs/model.md §15.2)
                                    -- also: ignored (unknown word heard in quorum)
    speaker_state VARCHAR NOT NULL,
    hearer_state VARCHAR NOT NULL,
    speaker_in_nest BOOLEAN NOT NULL,
    hearer_in_nest BOOLEAN NOT NULL,
    speaker_x DOUBLE NOT NULL,
    speaker_y DOUBLE NOT NULL,
    hearer_x DOUBLE NOT NULL,
    hearer_y DOUBLE NOT NULL
);

-- Every word, at its creation (docs/model.md §5).
CREATE TABLE IF NOT EXISTS words (
    run_id VARCHAR NOT NULL,
    word BIGINT NOT NULL,
    t_created DOUBLE NOT NULL,
    creator INTEGER NOT NULL,
    source VARCHAR NOT NULL,        -- A | B: the source nearest the creator
    creator_state VARCHAR NOT NULL, -- U | A | B
    how VARCHAR NOT NULL,           -- speaking (classic) | source_entry (spatial)
    tiebreak DOUBLE NOT NULL        -- random key: the last tie rule between extinctions
);

-- Each robot's first word (paper Fig. disco).
CREATE TABLE IF NOT EXISTS first_words (
    run_id VARCHAR NOT NULL,
    robot INTEGER NOT NULL,
    t DOUBLE NOT NULL,
    word BIGINT NOT NULL,
    origin VARCHAR NOT NULL,        -- Cr (created) | Re (received)
    state VARCHAR NOT NULL          -- Un (uncommitted) | Co (committed) at that instant
);

-- Creation and extinction of every word, in time order, with the vocabulary size after.
CREATE TABLE IF NOT EXISTS word_events (
    run_id VARCHAR NOT NULL,
    seq INTEGER NOT NULL,           -- order of the events within the run
    t DOUBLE NOT NULL,
    word BIGINT NOT NULL,
    event VARCHAR NOT NULL,         -- created | extinct
    holders_before INTEGER,         -- extinct: holders at the start of that control step
    vocab_size INTEGER NOT NULL     -- distinct words present after the event
);

-- Every proximity edge (record_contacts on): a maximal interval during which two robots
-- are within d_comm of each other, found analytically from the segments (the relative
-- motion of two straight segments is a quadratic in time). robot_i < robot_j.
CREATE TABLE IF NOT EXISTS contacts (
    run_id VARCHAR NOT NULL,
    robot_i INTEGER NOT NULL,
    robot_j INTEGER NOT NULL,
    t_start DOUBLE NOT NULL,
    t_end DOUBLE NOT NULL,
    state_i VARCHAR NOT NULL,       -- commitment of each robot at t_start: U | A | B
    state_j VARCHAR NOT NULL,
    in_nest_i BOOLEAN NOT NULL,     -- whether each robot was inside the nest at t_start
    in_nest_j BOOLEAN NOT NULL
);

-- Every event of the category game (docs/model.md §9): a category created on source entry
-- ('created') or by a hearer for a message no category covers ('created_heard'), merged
-- (the surviving category, with its new disc) and 'absorbed' (a category merged into
-- another), 'word_added' or 'collapsed' (the naming game on its inventory), 'dropped'
-- (its robot failed, docs/model.md §16.4).
CREATE TABLE IF NOT EXISTS categories (
    run_id VARCHAR NOT NULL,
    t DOUBLE NOT NULL,
    robot INTEGER NOT NULL,
    category BIGINT NOT NULL,       -- unique within the run
    event VARCHAR NOT NULL,
    x DOUBLE NOT NULL,              -- prototype centre and radius after the event
    y DOUBLE NOT NULL,
    radius DOUBLE NOT NULL,
    source VARCHAR NOT NULL,        -- A | B: the source nearest the centre
    n_words INTEGER NOT NULL        -- inventory size after the event
);
