# docs/model.md §16.4 to §16.6: robots and channels that fail. One factor at a time
# (the others at 0), the spatial game under strong cross-inhibition at P_s = 0.001,
# 20 runs per level, 8000 s without stop at convergence, so that the foraging decision,
# the language's convergence and the class of the last two words are all observed.
experiment: env_robustness
description: message loss, robot failures at 2000 s, missed source entries
seeds: 20
game: spatial
p_sigma: 0.7
p_s: 0.001
t_max: 8000
stop_at_convergence: false
failure_at: 2000.0
grid:
  message_loss: [0.0, 0.2, 0.4, 0.6, 0.8]
