# Paper section 3 (Figs. cv, cvSpread, disco, S1-S4): the classic naming game under strong
# cross-inhibition (P_rho 0.7, P_sigma 0.7) at P_s = 0.002; 100 runs, each stopped at
# convergence or t_max = 12000 s.
experiment: classic_strong_ps002
seeds: 100
game: classic
p_rho: 0.7
p_sigma: 0.7
p_s: 0.002
t_max: 12000
stop_at_convergence: true
