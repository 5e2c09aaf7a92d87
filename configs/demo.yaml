# The demo of `make demo`: the paper's experiments on a small scale. Foraging only
# (Fig. nss_end) and both naming games (Figs. cv, cvSpread, disco) under strong and weak
# cross-inhibition at P_s = 0.001, 20 seeds each: 120 runs, about a minute on 2 cores.
# Naming-game runs stop at convergence; foraging-only runs last 12000 s. Contacts are
# recorded, so analysis/notebooks/interaction_network.ipynb runs on this database.
experiment: demo
description: foraging and naming games, strong vs weak cross-inhibition, 20 seeds each
seeds: 20
p_s: 0.001
record_contacts: true     # proximity edges, for sql/ queries and the notebook
grid:
  game: [none, classic, spatial]
  p_sigma: [0.7, 0.1]     # strong, weak (p_rho = 0.7 in both)
