# Beyond the paper (docs/model.md §15.1): frequency-biased speaking (exponent 1) with
# counts decaying at 0.002 per second (time constant 500 s, half-life 347 s).
experiment: beyond_frequency_decay
speaker_choice: frequency
speaker_exponent: 1.0
frequency_decay: 0.002
seeds: "1000:1050"
p_rho: 0.7
p_s: 0.001
t_max: 12000
stop_at_convergence: true
grid:
  game: [classic, spatial]
  p_sigma: [0.7, 0.1]
