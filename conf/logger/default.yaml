defaults:
  - /schema/logger/default@_here_
wandb:
  mode: offline
  project: locomanip
rerun:
  enabled: true
  eval_every: 0
  eval_steps: 250
progress: true
print_every: 10
