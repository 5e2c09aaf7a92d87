# Beyond the paper (docs/model.md §15.1) at N = 1000 on the scaled arena (docs/model.md
# §1.1): frequency-biased speaking, a word said in proportion to its count (exponent 1),
# counts without decay; otherwise the keys of configs/beyond/frequency.yaml.
experiment: beyond_frequency_n1000
description: >-
  Frequency-biased speaking (exponent 1, no decay) at N = 1000 on the scaled arena
  (arena_scale density), P_s = 0.001, classic and spatial games, strong and weak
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
speaker_choice: frequency
speaker_exponent: 1.0
frequency_decay: 0.0
seeds: "1000:1020"
p_rho: 0.7
p_s: 0.001
t_max: 12000
stop_at_convergence: true
grid:
  game: [classic, spatial]
  p_sigma: [0.7, 0.1]
