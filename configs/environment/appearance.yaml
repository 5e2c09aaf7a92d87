# docs/model.md §16.3, experiment 2: a third source C appears at (0, 2.5) at t = 3000 s,
# as far from the nest as A and B. Is it discovered, named and kept? The naming games
# create words only in empty inventories (appearance_category.yaml: the category game,
# which creates a category wherever a robot enters a source outside its categories).
# 30 runs of each naming game, weak cross-inhibition, no stop at convergence.
experiment: env_appearance
description: source C appears at 3000 s, naming games
seeds: 30
p_sigma: 0.1
p_s: 0.002
t_max: 12000
stop_at_convergence: false
source_events:
  - {t: 3000.0, action: add, x: 0.0, y: 2.5, radius: 0.3}
grid:
  game: [spatial, classic]
