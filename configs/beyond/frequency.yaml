# Beyond the paper (docs/model.md §15.1): frequency-biased speaking, a word said in
# proportion to its count (exponent 1), counts without decay.
experiment: beyond_frequency
speaker_choice: frequency
speaker_exponent: 1.0
frequency_decay: 0.0
seeds: "1000:1050"
p_rho: 0.7
p_s: 0.001
t_max: 12000
stop_at_convergence: true
grid:
  game: [classic, spatial]
  p_sigma: [0.7, 0.1]
