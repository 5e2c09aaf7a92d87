# docs/model.md §16.2, experiment 3: sources that deplete and regrow. Each source holds
# 150 units (a visit takes one) and regains 0.03 unit per second, enough for one or two
# robots. A swarm that commits to one source empties it, abandons it and moves on: does
# the spatial game's vocabulary track the alternation of the exploited source? 30 runs,
# strong cross-inhibition, no stop at convergence.
experiment: env_depletion
description: depleting sources with regrowth, spatial game
seeds: 30
game: spatial
p_sigma: 0.7
p_s: 0.002
source_capacity: 150
source_regrowth: 0.03
stop_at_convergence: false
