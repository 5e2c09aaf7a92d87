# docs/model.md §16.4: a fraction of the robots stops for good at 2000 s (see
# robustness.yaml for the setting).
experiment: env_failures
description: robot failures at 2000 s
seeds: 20
game: spatial
p_sigma: 0.7
p_s: 0.001
t_max: 8000
stop_at_convergence: false
failure_at: 2000.0
grid:
  failure_fraction: [0.1, 0.2, 0.4]
