# @package _global_
# The lower stage on this 2-core machine: one core, the CPU network widths, the upper
# recipe's learning-rate lesson (a fixed 1e-3; the KL rule held the rate far below it on small
# mini-batches). Resume a stopped run with resume=runs/lower/<run>.
env:
  num_envs: 1024
  num_threads: 1
algo:
  actor_hidden: [256, 128, 64]
  critic_hidden: [256, 128, 64]
  torch_threads: 1
  lr_schedule: fixed
  learning_rate: 1.0e-3
iterations: 15000
save_every: 20
milestone_every: 200
