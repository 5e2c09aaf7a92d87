# A documented variant of paper section 5 (not the default model): the speaker also sends
# its category's radius, and every category of the hearer that overlaps that disc matches
# (category_match: overlap) instead of only those containing the prototype centre. Under
# docs/model.md's rule disjoint prototypes never merge, and small r0 does not converge.
experiment: category_overlap
seeds: 100
game: category
category_match: overlap
p_s: 0.001
p_rho: 0.7
p_sigma: 0.0
t_max: 40000
stop_at_convergence: true
grid:
  r0: [0.2, 0.3, 0.4]
