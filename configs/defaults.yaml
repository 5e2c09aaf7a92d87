# Every default of the model, once (docs/model.md). Experiment files override a few keys.
# Units: metres, seconds, radians. Keys are the model's symbols in snake case and are
# also the columns of the `runs` table.

# --- swarm and world (docs/model.md §1, §2) ---
n_robots: 50            # N
area_radius: 0.3        # R, radius of nest and sources
source_distance: 2.5    # d, nest centre to each source centre (A at -d, B at +d on x)
v: 0.1                  # straight-line speed (m/s)
wheel_base: 0.053       # L; rotation in place at omega = 2 v / L = 3.77 rad/s
body_radius: 0.035      # used only by collision avoidance
d_comm: 0.2             # d_I, communication range (centre to centre)
tau_c: 0.1              # control step; every per-step probability lives on this grid
start_square: 0.8       # robots start uniformly in a square of this side centred on the nest
arena_scale: none       # [choice] none | density: radii and start square grow with sqrt(N / 50) | similar: every length and v too

# --- time (docs/model.md §3, §7) ---
t_max: 12000.0          # end of a run when it does not stop earlier
t_warmup: 200.0         # blind random walk: no communication, no perception, no homing

# --- exploration: correlated random walk (docs/model.md §4) ---
crw_rho: 0.5            # wrapped Cauchy concentration of the turn angles
crw_sigma: 2.0          # scale (s) of the run durations |X|
crw_alpha: 2.0          # [choice] stability index of X: 2 = Gaussian N(0, crw_sigma), < 2 = Levy walk
p_return: 0.002         # [choice] per-step probability that an explorer starts homing

# --- foraging decisions (docs/model.md §4) ---
p_rho: 0.7              # recruitment probability
p_sigma: 0.7            # cross-inhibition probability (0.7 strong, 0.1 weak)
p_alpha: 0.0            # per-step abandonment probability (0 in the paper)
interaction: per_visit  # [choice] per_visit | per_step
p_read: 0.3             # [choice] per_visit: probability of reading one message at a nest visit
visit: uniform          # [choice] uniform | depth: how target points in an area are drawn
nest_dwell_s: 0.0       # [choice] mean pause of a committed robot at its nest point (s), 0: none
sender_anywhere: false  # [choice] false: a nest message comes from a robot inside the nest;
                        # true: from any robot within d_comm of the reader in the nest

# --- collision avoidance (docs/model.md §2) ---
avoidance: false        # [choice] off by default
avoid_gap: 0.03         # avoidance triggers at 2 * body_radius + avoid_gap centre distance
avoid_straight_s: 1.0   # after turning away, travel straight this long before resuming
avoid_visit: resume     # [choice] resume | end: a manoeuvre that leaves a robot inside the area
                        # it was heading for ends its visit there (end) or not (resume)

# --- plug-ins (abm.registry; docs/extending.md) ---
behaviour: foraging     # the foraging state machine of docs/model.md §4

# --- language game (docs/model.md §5 to §9) ---
game: none              # none | classic | spatial | category
p_s: 0.001              # per-step speaking probability
hear_while_speaking: false   # [choice] a robot does not hear in a step in which it speaks
uncommitted_play: speak_hear # [choice] speak_hear | hear | none: what uncommitted robots play
second_letter_at: t2         # [choice] t2 | t_conv: when the second-last word's letter is read
speaker_choice: uniform      # beyond the paper (docs/model.md §15.1): uniform | frequency,
                             # a speaker favours the words it has met most
speaker_exponent: 1.0        # frequency: P(word) proportional to count ** speaker_exponent
frequency_decay: 0.0         # frequency: counts decay as exp(-frequency_decay * dt), per s
quorum: 1.0                  # beyond the paper (docs/model.md §15.2): a robot one of whose
                             # words fills more than this share of its last quorum_window
                             # games as hearer ignores unknown words, creates none; 1: off
quorum_window: 10            # quorum: games as hearer a robot remembers
stop_at_convergence: true    # stop the run at the convergence instant t*
r0: 0.3                 # category game: initial category radius
category_match: centre  # [choice] centre: a hearer's categories containing the received
                        # prototype centre match (docs/model.md §9); overlap: those overlapping
                        # the speaker's category disc (radius sent too); r0disc: those
                        # overlapping the disc of radius r0 around the received centre

# --- environments that change, robots and channels that fail (docs/model.md §16) ---
sources: null           # list of [x, y, radius]; null: A at (-source_distance, 0), B at (+, 0)
source_capacity: null   # units per source, a source visit takes one; null: unlimited
source_regrowth: 0.0    # units a source regains per second, up to its capacity
source_events: null     # list of {t, action: add|move|remove, source, x, y, radius}
message_loss: 0.0       # probability that a broadcast or a nest message is not received
area_detection_noise: 0.0  # probability that a robot misses a source entry
failure_fraction: 0.0   # fraction of robots that stop for good at failure_at
failure_at: 0.0         # (s)
failure_rate: 0.0       # per robot and second: working robots stop for good at this rate

# --- locked populations (docs/model.md §8) ---
locked: none            # none | committed | exploring
locked_p: 25            # locked: committed -> |P_A| = locked_p, |P_B| = N - locked_p

# --- records ---
snapshot_every_s: 10.0  # snapshots of population counts (and game observables)
record_trajectories: false   # write the `segments` table (every motion segment)
record_contacts: false       # write the `contacts` table (exact proximity intervals)
