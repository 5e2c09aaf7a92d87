experiment: scale_spatial_n10000
description: >-
  The largest swarm of the scaling study: 10000 robots on the scaled arena (arena_scale
  density), the spatial game at P_s = 0.001, no stop at convergence, 12000 s, one run
  (make bench-scale times it; docs/performance.md).
n_robots: 10000
arena_scale: density
game: spatial
p_s: 0.001
stop_at_convergence: false
seeds: 1
