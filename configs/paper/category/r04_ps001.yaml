# Paper section 5 (Figs. catEvo, catBox, S6): the spatial category game with initial
# radius r0 = 0.4 at P_s = 0.001, no cross-inhibition (P_sigma = 0, so both sources stay
# exploited); 100 runs, each stopped at word convergence or t_max = 40000 s.
experiment: category_r04_ps001
seeds: 100
game: category
r0: 0.4
p_s: 0.001
p_rho: 0.7
p_sigma: 0.0
t_max: 40000
stop_at_convergence: true
