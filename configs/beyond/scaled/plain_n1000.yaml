# Beyond the paper (docs/model.md §15.3) at N = 1000 on the scaled arena (docs/model.md
# §1.1): the reference, the paper's minimal naming game (uniform word choice, no quorum).
# The other keys are those of configs/beyond/plain.yaml; the other files of this folder
# change one option each, as their N = 50 counterparts do.
experiment: beyond_plain_n1000
description: >-
  The plain minimal naming game at N = 1000 on the scaled arena (arena_scale density),
  P_s = 0.001, classic and spatial games, strong and weak cross-inhibition, stopped at
  convergence or 12000 s.
  Seeds: 20 (1000 to 1019, the first 20 of the N = 50 files), the same for every file of
  configs/beyond/scaled/ (common random numbers). Why 20: the N = 1000 runs are held to
  about 15 CPU-minutes on one worker; one run of each variant and condition, measured
  first, cost 3.4 s of CPU on average (all converged by 1300 s), so 3 variants x 4
  conditions x 20 seeds = 240 runs were estimated at 14 CPU-minutes (they took 15.4, on a
  machine shared with another job). The same budget leaves out the variants frequency +
  decay and frequency + quorum of configs/beyond/.
n_robots: 1000
arena_scale: density
seeds: "1000:1020"
p_rho: 0.7
p_s: 0.001
t_max: 12000
stop_at_convergence: true
grid:
  game: [classic, spatial]
  p_sigma: [0.7, 0.1]
