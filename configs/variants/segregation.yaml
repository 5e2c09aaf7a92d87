# How the visit geometry segregates the two populations in the nest (docs/model.md §4 quotes a
# reference implementation: committed robots in the nest with no other-population
# neighbour 52 % of the time with uniform visits, 90 % with depth visits, 25/25 split).
# Locked 25/25 populations with trajectories, measured by
# analysis.trajectories.nest_segregation over [1000, 4000] s.
experiment: segregation
seeds: 3
game: none
locked: committed
locked_p: 25
t_max: 4000
record_trajectories: true
grid:
  visit: [uniform, depth]
