# docs/model.md §16.6: robots miss source entries (see robustness.yaml for the setting).
experiment: env_noise
description: missed source entries
seeds: 20
game: spatial
p_sigma: 0.7
p_s: 0.001
t_max: 8000
stop_at_convergence: false
grid:
  area_detection_noise: [0.25, 0.5, 0.75]
