# The fidelity study, stage 1 (docs/fidelity.md): a Morris screening of the readings of
# docs/model.md §12 and the walk and time-scale keys, on the naming game (spatial, strong
# and weak cross-inhibition, P_s = 0.001) and on foraging only (strong and weak). 4 seeds
# a point: a screening of effects, not a test of claims (stage 2, naming_fit.yaml, has
# more seeds, the classic game, interaction (per_step costs ~10x a run) and the contacts
# for the topology analysis). second_letter_at costs no runs (both class weight sets are
# stored). abm explore configs/explore/naming.yaml
study: naming
description: Morris screening of the fidelity readings (docs/model.md §12)
design: morris
trajectories: 3
levels: 4
sample_seed: 7
seeds: 4
factors:
  p_read: {range: [0.1, 1.0]}
  p_return: {range: [0.0005, 0.02], log: true}
  nest_dwell_s: {range: [0.0, 9.0]}
  crw_sigma: {range: [1.0, 4.0], log: true}
  crw_alpha: {range: [1.1, 2.0]}
  uncommitted_play: [speak_hear, hear, none]
  visit: [uniform, depth]
  second_letter_at: [t2, t_conv]
extra_points:
  - {}                                   # the literal defaults
bases:
  - spatial_strong: {game: spatial, p_rho: 0.7, p_sigma: 0.7, p_s: 0.001, t_max: 12000}
  - spatial_weak: {game: spatial, p_rho: 0.7, p_sigma: 0.1, p_s: 0.001, t_max: 12000}
  - forage_strong: {game: none, p_rho: 0.7, p_sigma: 0.7, t_max: 12000}
  - forage_weak: {game: none, p_rho: 0.7, p_sigma: 0.1, t_max: 12000}
