# Beyond the paper (docs/model.md §15.2) at N = 1000 on the scaled arena (docs/model.md
# §1.1): quorum sensing, a robot nine or ten of whose last ten games as hearer were one
# word (share > 0.8) ignores unknown words; otherwise the keys of configs/beyond/quorum.yaml.
experiment: beyond_quorum_n1000
description: >-
  Quorum sensing (share > 0.8 of the last 10 games as hearer) at N = 1000 on the scaled
  arena (arena_scale density), P_s = 0.001, classic and spatial games, strong and weak
  cross-inhibition, stopped at convergence or 12000 s.
  Seeds: 20 (1000 to 1019, the first 20 of the N = 50 files), the same for every file of
  configs/beyond/scaled/ (common random numbers). Why 20: the N = 1000 runs are held to
  about 15 CPU-minutes on one worker; one run of each variant and condition, measured
  first, cost 3.4 s of CPU on average (all converged by 1300 s), so 3 variants x 4
  conditions x 20 seeds = 240 runs were estimated at 14 CPU-minutes (they took 15.4, on a
  machine shared with another job). The same budget leaves out the variants frequency +
  decay and frequency + quorum of configs/beyond/.
n_robots: 1000
arena_scale: density
quorum: 0.8
quorum_window: 10
seeds: "1000:1020"
p_rho: 0.7
p_s: 0.001
t_max: 12000
stop_at_convergence: true
grid:
  game: [classic, spatial]
  p_sigma: [0.7, 0.1]
