# Beyond the paper (docs/model.md §15): both options together, frequency-biased speaking
# with decaying counts (exponent 1, 0.002 per second) and quorum sensing (0.8 of 10 games).
experiment: beyond_frequency_quorum
speaker_choice: frequency
speaker_exponent: 1.0
frequency_decay: 0.002
quorum: 0.8
quorum_window: 10
seeds: "1000:1050"
p_rho: 0.7
p_s: 0.001
t_max: 12000
stop_at_convergence: true
grid:
  game: [classic, spatial]
  p_sigma: [0.7, 0.1]
