# The demo of `make demo`: the paper's foraging experiment (Fig. nss_end) on a small
# scale, strong and weak cross-inhibition, 20 seeds each, 12000 s per run.
experiment: demo
description: foraging only, strong vs weak cross-inhibition (Fig. nss_end, 20 seeds each)
seeds: 20
game: none
grid:
  p_sigma: [0.7, 0.1]     # strong, weak (p_rho = 0.7 in both)
