# docs/model.md §16.2, experiment 3: sources that deplete and regrow. Each source holds
# 1000 units (a visit takes one, a committed robot makes about one visit a minute) and
# regains 0.3 unit per second, enough for about 18 robots: a swarm that commits to one
# source empties it in about 40 minutes, abandons it, moves to the other, which has
# regrown meanwhile. Does the spatial game's vocabulary track this alternation? 30 runs,
# strong cross-inhibition, no stop at convergence.
experiment: env_depletion
description: depleting sources with regrowth, spatial game
seeds: 30
game: spatial
p_sigma: 0.7
p_s: 0.002
source_capacity: 1000
source_regrowth: 0.3
stop_at_convergence: false
