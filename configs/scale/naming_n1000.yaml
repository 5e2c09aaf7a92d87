experiment: scale_naming_n1000
description: >-
  Both naming games on the scaled arena (arena_scale density, docs/model.md §1.1) with
  N = 1000 robots, strong cross-inhibition, P_s = 0.001, stop at convergence or 12000 s
  (300 seeds: the scale study's budget, docs/results_scale.md).
n_robots: 1000
arena_scale: density
p_s: 0.001
stop_at_convergence: true
grid:
  game: [classic, spatial]
seeds: 300
