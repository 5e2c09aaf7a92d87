# The fidelity study, nest interaction scheme (docs/model.md §4.7): one read per nest
# visit with probability p_read (the default) against one read per control step in the
# nest (the literal reading of the paper, about 10x the cost of a run), on foraging only,
# strong and weak cross-inhibition: what the scheme does to the decision times.
# abm explore configs/explore/interaction.yaml
study: interaction
description: per_visit against per_step nest interactions (foraging only)
design: factorial
seeds: 3
factors:
  interaction: [per_visit, per_step]
bases:
  - forage_strong: {game: none, p_rho: 0.7, p_sigma: 0.7, t_max: 12000}
  - forage_weak: {game: none, p_rho: 0.7, p_sigma: 0.1, t_max: 12000}
