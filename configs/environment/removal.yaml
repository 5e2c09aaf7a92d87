# docs/model.md §16.3, experiment 1: source B vanishes at t = 1500 s while a weakly
# cross-inhibited swarm is still split between the sources and its language has not
# converged yet (P_s = 0.0006: median convergence about 3000 s). How long until the naming
# game's vocabulary stops naming B (no word of B left)? removal_control.yaml runs the same
# seeds with B kept, for comparison; removal_category.yaml asks whether the category game
# keeps a category for B. 30 runs of each naming game, no stop at convergence.
experiment: env_removal
description: source B removed at 1500 s, naming games
seeds: 30
p_sigma: 0.1
p_s: 0.0006
stop_at_convergence: false
source_events:
  - {t: 1500.0, action: remove, source: B}
grid:
  game: [spatial, classic]
