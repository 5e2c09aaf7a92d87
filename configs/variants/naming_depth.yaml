# A documented variant of paper section 3 (not the default model): visits with the
# `depth` geometry (head for an area's centre, turn back at a depth U[0, R] past its edge),
# which segregates the committed populations in the nest, with p_read = 0.5 as docs/model.md §4
# pairs them. Same games, conditions and P_s values as configs/paper/naming/.
experiment: naming_depth
seeds: 100
visit: depth
p_read: 0.5
p_rho: 0.7
t_max: 12000
stop_at_convergence: true
grid:
  game: [classic, spatial]
  p_sigma: [0.1, 0.7]
  p_s: [0.0003, 0.0006, 0.001, 0.002]
