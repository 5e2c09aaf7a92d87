experiment: scale_similar_n5000
description: >-
  Both naming games on the similar arena (arena_scale similar, docs/model.md §1.1: every
  length and the speed times sqrt(N / 50), so the crowding stays the paper's) with
  N = 5000 robots, strong cross-inhibition, P_s = 0.001, stop at convergence or 12000 s
  (12 seeds: the scale study's budget, docs/results_scale.md).
n_robots: 5000
arena_scale: similar
p_s: 0.001
stop_at_convergence: true
grid:
  game: [classic, spatial]
seeds: 12
