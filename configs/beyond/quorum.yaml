# Beyond the paper (docs/model.md §15.2): quorum sensing, a robot nine or ten of whose last
# ten games as hearer were one word (share > 0.8) ignores unknown words.
experiment: beyond_quorum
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
