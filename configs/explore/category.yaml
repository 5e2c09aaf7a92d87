# The fidelity study, category game (docs/fidelity.md): the three readings of category
# matching (docs/model.md §12.4) as points, each run on the paper's r0 values at a low and
# a high P_s (P_sigma = 0, t_max = 40000 s, stop at word convergence), 6 seeds a cell, so
# that every point carries the claims C29-C38 that need r0 and P_s; one extra seed per r0
# at P_s = 0.002 records contacts for the topology analysis.
# abm explore configs/explore/category.yaml
study: category
description: category matching (centre, overlap, r0disc) x r0 x P_s
design: factorial
seeds: 6
factors:
  category_match: [centre, overlap, r0disc]
bases:
  - cat: {game: category, p_rho: 0.7, p_sigma: 0.0, t_max: 40000,
          grid: {r0: [0.2, 0.3, 0.4], p_s: [0.0006, 0.002]}}
  - cat_contacts: {game: category, p_rho: 0.7, p_sigma: 0.0, t_max: 40000, p_s: 0.002,
                   record_contacts: true, seeds: [100], grid: {r0: [0.2, 0.3, 0.4]}}
