# docs/model.md §16.3, experiment 1: source B vanishes at t = 3000 s while a weakly
# cross-inhibited swarm is still split between the two sources. How long until the naming
# game's vocabulary stops naming B (no word of B left), and does the category game keep a
# category for B (the paper's "complete description of the environment even when sources
# are not relevant any more")? Both games, 30 runs each, no stop at convergence.
experiment: env_removal
description: source B removed at 3000 s (naming games) or 8000 s (category game)
seeds: 30
p_sigma: 0.1
p_s: 0.002
stop_at_convergence: false
source_events:
  - {t: 3000.0, action: remove, source: B}
grid:
  game: [spatial, classic]
