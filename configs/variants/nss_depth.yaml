# Foraging only under the `depth` visit geometry with p_read = 0.5 (the variant of
# configs/variants/naming_depth.yaml): how its foraging dynamics compare with Fig. nss_end.
experiment: nss_depth
seeds: 100
game: none
visit: depth
p_read: 0.5
p_rho: 0.7
grid:
  p_sigma: [0.7, 0.1]
