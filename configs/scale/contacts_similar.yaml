experiment: scale_contacts_similar
description: >-
  Contacts on the similar arena (arena_scale similar, docs/model.md §1.1): the spatial
  naming game at N = 50, 200 and 1000, P_s = 0.001, 2000 s without stop at convergence,
  every contact recorded (record_contacts), 6 seeds per N. The scale study reads how long
  a contact lasts and how many a robot has per second against N
  (docs/results_scale.md, "Contacts").
arena_scale: similar
game: spatial
p_s: 0.001
stop_at_convergence: false
t_max: 2000
record_contacts: true
grid:
  n_robots: [50, 200, 1000]
seeds: 6
