# Fig. neigh under the `depth` visit geometry (a documented variant): how much more the
# nest segregates the two populations than with uniform visit points.
experiment: neigh_depth
seeds: 2
game: none
locked: committed
visit: depth
t_max: 4000
record_contacts: true
grid:
  locked_p: [0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17, 18, 19, 20, 21, 22, 23, 24, 25, 26, 27, 28, 29, 30, 31, 32, 33, 34, 35, 36, 37, 38, 39, 40, 41, 42, 43, 44, 45, 46, 47, 48, 49, 50]
