# docs/model.md §16.3, experiment 1, the control: removal.yaml's runs with source B kept
# (same seeds), so that forgetting B after its removal can be told from the language's
# own convergence.
experiment: env_removal_control
description: control of removal.yaml, B kept
seeds: 30
p_sigma: 0.1
p_s: 0.0006
stop_at_convergence: false
grid:
  game: [spatial, classic]
