-- The store's tables, defined once. abm.records writes exactly these columns (a test
-- checks), one transaction per run: a run is in the database whole or not at all.
-- Times in seconds, positions in metres, headings in radians.
-- Commitment states: 'U' uncommitted, 'A' / 'B' committed to source A / B.
-- Areas: 'nest', 'A', 'B', or NULL outside all three.

-- One row per run: identity, outcome, and every configuration key (MODEL.md symbols).
CREATE TABLE IF NOT EXISTS runs (
    run_id VARCHAR PRIMARY KEY,     -- hash of (experiment, resolved config, seed)
    experiment VARCHAR NOT NULL,
    seed BIGINT NOT NULL,
    status VARCHAR NOT NULL,        -- 'ok' or 'failed'
    error VARCHAR,                  -- the exception text of a failed run
    swept VARCHAR,                  -- comma-separated keys the experiment's grid sweeps
    t_end DOUBLE,                   -- simulated time at which the run stopped
    wall_s DOUBLE,                  -- wall-clock seconds of the simulation
    n_events BIGINT,                -- SimPy events processed
    n_a_end INTEGER,                -- |P_A|, |P_B|, |P_U| at t_end
    n_b_end INTEGER,
    n_u_end INTEGER,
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
    avoidance BOOLEAN,
    avoid_gap DOUBLE,
    avoid_straight_s DOUBLE,
    game VARCHAR,
    p_s DOUBLE,
    hear_while_speaking BOOLEAN,
    stop_at_convergence BOOLEAN,
    r0 DOUBLE,
    locked VARCHAR,
    locked_p INTEGER,
    snapshot_every_s DOUBLE,
    record_trajectories BOOLEAN,
    record_contacts BOOLEAN
);

-- Every change of commitment (MODEL.md 4).
CREATE TABLE IF NOT EXISTS commitment_events (
    run_id VARCHAR NOT NULL,
    t DOUBLE NOT NULL,
    robot INTEGER NOT NULL,
    old_state VARCHAR NOT NULL,
    new_state VARCHAR NOT NULL,
    cause VARCHAR NOT NULL,         -- discovery | recruitment | cross_inhibition | abandonment
    partner INTEGER                 -- the sender of the message (NULL: none)
);

-- Population counts every snapshot_every_s, plus one row at t_end.
CREATE TABLE IF NOT EXISTS snapshots (
    run_id VARCHAR NOT NULL,
    t DOUBLE NOT NULL,
    n_a INTEGER NOT NULL,
    n_b INTEGER NOT NULL,
    n_u INTEGER NOT NULL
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
