# docs/model.md §16.3, experiment 2, the category game (P_sigma 0, r0 = 0.4): a third
# source C appears at (0, 2.5) at t = 3000 s. Is it discovered, named and kept?
experiment: env_appearance_category
description: source C appears at 3000 s, category game
seeds: 30
game: category
p_sigma: 0.0
p_s: 0.002
r0: 0.4
t_max: 12000
stop_at_convergence: false
source_events:
  - {t: 3000.0, action: add, x: 0.0, y: 2.5, radius: 0.3}
