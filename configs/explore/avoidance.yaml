# Collision avoidance (docs/model.md §2.6) against point robots that pass through each
# other (the default): what the paper's obstacle avoidance does to the claims. The paper's
# e-pucks avoid each other and crowd and queue in the nest; docs/model.md §12.1 names the
# time robots spend in the nest as one lever of the time scales of foraging against
# language, and nest_dwell_s as the cheapest stand-in for that crowding. This study runs
# the mechanism itself, as docs/model.md §2.6 has it and with option avoid_visit: end (a
# manoeuvre that leaves a robot inside the area it was heading for ends its visit there):
# both naming games under strong and weak cross-inhibition (P_s = 0.001, contacts recorded
# for the topology analysis), 50 seeds each, and foraging only, 30 seeds each (a 12000 s
# foraging run with avoidance costs about 25 s of CPU; at 20 and 12 seeds, two engines'
# realisations disagreed on what the contact network predicts).
# make avoidance, or abm explore configs/explore/avoidance.yaml
study: avoidance
description: collision avoidance on and off, with a manoeuvre inside the target area resuming the trip or ending the visit (avoid_visit), both naming games and foraging only
design: factorial
seeds: 50
factors:
  avoidance: [false, true]
  avoid_visit: [resume, end]  # inert without avoidance: those two points run alike
bases:
  - spatial_strong: {game: spatial, p_rho: 0.7, p_sigma: 0.7, p_s: 0.001, t_max: 12000,
                     record_contacts: true}
  - spatial_weak: {game: spatial, p_rho: 0.7, p_sigma: 0.1, p_s: 0.001, t_max: 12000,
                   record_contacts: true}
  - classic_strong: {game: classic, p_rho: 0.7, p_sigma: 0.7, p_s: 0.001, t_max: 12000,
                     record_contacts: true}
  - classic_weak: {game: classic, p_rho: 0.7, p_sigma: 0.1, p_s: 0.001, t_max: 12000,
                   record_contacts: true}
  - forage_strong: {game: none, p_rho: 0.7, p_sigma: 0.7, t_max: 12000, seeds: 30}
  - forage_weak: {game: none, p_rho: 0.7, p_sigma: 0.1, t_max: 12000, seeds: 30}
