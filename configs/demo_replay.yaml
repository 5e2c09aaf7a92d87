# The run `make demo` animates (abm render): one spatial-game run under weak
# cross-inhibition with every motion segment recorded.
experiment: demo_replay
seeds: 1
game: spatial
p_sigma: 0.1
p_s: 0.002
record_trajectories: true
record_contacts: true
