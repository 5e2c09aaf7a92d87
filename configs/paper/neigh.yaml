# Paper Fig. neigh (docs/model.md §8): locked populations. Every robot is committed from the start
# and never changes, |P_A| = locked_p and |P_B| = 50 - locked_p, for every locked_p in
# 0..50; contacts are recorded and P_Sigma(|N| = n) is measured over t in [1000, 4000] s
# (after warm-up and the first loops). configs/paper/neigh_exploring.yaml is the
# all-exploring reference.
experiment: neigh
seeds: 2
game: none
locked: committed
t_max: 4000
record_contacts: true
grid:
  locked_p: [0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17, 18, 19, 20, 21, 22, 23, 24, 25, 26, 27, 28, 29, 30, 31, 32, 33, 34, 35, 36, 37, 38, 39, 40, 41, 42, 43, 44, 45, 46, 47, 48, 49, 50]
