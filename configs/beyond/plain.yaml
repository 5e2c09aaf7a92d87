# Beyond the paper (docs/model.md §15.3): the reference, the paper's minimal naming game
# (uniform word choice, no quorum), at N = 50 on the paper's arena, P_s = 0.001, classic and
# spatial games under strong and weak cross-inhibition. The other files of this folder
# change one option each and use the same seeds (common random numbers).
experiment: beyond_plain
seeds: "1000:1050"
p_rho: 0.7
p_s: 0.001
t_max: 12000
stop_at_convergence: true
grid:
  game: [classic, spatial]
  p_sigma: [0.7, 0.1]
