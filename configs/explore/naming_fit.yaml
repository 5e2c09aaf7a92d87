# The fidelity study, stage 2 (docs/fidelity.md): a full factorial on the keys that the
# Morris screening of naming.yaml found to set the time scales of foraging against
# language (nest reading p_read) and to segregate the populations in the nest (visit),
# p_return at its default, on both naming games under strong and weak cross-inhibition
# (P_s = 0.001, contacts recorded for the topology analysis) and on foraging only.
# The cell (uniform, 0.3) is the literal default. abm explore configs/explore/naming_fit.yaml
study: naming_fit
description: factorial of visit x p_read on both games and foraging only
design: factorial
seeds: 12
factors:
  visit: [uniform, depth]
  p_read: [0.3, 1.0]
bases:
  - spatial_strong: {game: spatial, p_rho: 0.7, p_sigma: 0.7, p_s: 0.001, t_max: 12000,
                     record_contacts: true}
  - spatial_weak: {game: spatial, p_rho: 0.7, p_sigma: 0.1, p_s: 0.001, t_max: 12000,
                   record_contacts: true}
  - classic_strong: {game: classic, p_rho: 0.7, p_sigma: 0.7, p_s: 0.001, t_max: 12000,
                     record_contacts: true}
  - classic_weak: {game: classic, p_rho: 0.7, p_sigma: 0.1, p_s: 0.001, t_max: 12000,
                   record_contacts: true}
  - forage_strong: {game: none, p_rho: 0.7, p_sigma: 0.7, t_max: 12000}
  - forage_weak: {game: none, p_rho: 0.7, p_sigma: 0.1, t_max: 12000}
