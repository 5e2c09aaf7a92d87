# docs/model.md §16.3, experiment 2, the category game (r0 = 0.4): a third source C
# appears at (0, 2.5) at t = 3000 s. Is it discovered, named and kept? Without
# cross-inhibition (the paper's category experiments) every robot is committed by then and
# nobody explores, so C cannot be found: weak cross-inhibition keeps a few explorers.
experiment: env_appearance_category
description: source C appears at 3000 s, category game, weak cross-inhibition
seeds: 30
game: category
p_sigma: 0.1
p_s: 0.002
r0: 0.4
t_max: 12000
stop_at_convergence: false
source_events:
  - {t: 3000.0, action: add, x: 0.0, y: 2.5, radius: 0.3}
