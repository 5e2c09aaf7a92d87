# docs/model.md §16.3, experiment 1, the category game: both sources exploited (P_sigma 0),
# categories converged by about 5000 s at r0 = 0.4, P_s = 0.002 (docs/results.md); source
# B vanishes at 8000 s. Does the swarm keep its category for B until t_max = 20000 s?
experiment: env_removal_category
description: category game, source B removed at 8000 s
seeds: 30
game: category
p_sigma: 0.0
p_s: 0.002
r0: 0.4
t_max: 20000
stop_at_convergence: false
source_events:
  - {t: 8000.0, action: remove, source: B}
