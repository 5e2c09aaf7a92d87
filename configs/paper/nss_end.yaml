# Paper Fig. nss_end (docs/model.md §10): foraging only, strong and weak cross-inhibition,
# 100 runs each, 12000 s.
experiment: nss_end
description: foraging only, strong (p_sigma 0.7) vs weak (p_sigma 0.1) cross-inhibition
seeds: 100
game: none
p_rho: 0.7
t_max: 12000
grid:
  p_sigma: [0.7, 0.1]
