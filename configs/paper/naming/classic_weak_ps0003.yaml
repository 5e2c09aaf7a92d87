# Paper section 3 (Figs. cv, cvSpread, disco, S1-S4): the classic naming game under weak
# cross-inhibition (P_rho 0.7, P_sigma 0.1) at P_s = 0.0003; 100 runs, each stopped at
# convergence or t_max = 12000 s.
experiment: classic_weak_ps0003
seeds: 100
game: classic
p_rho: 0.7
p_sigma: 0.1
p_s: 0.0003
t_max: 12000
stop_at_convergence: true
