# @package _global_
# The first release's CPU budget (its Table IV in git history; the shipped policy's recipe is
# now experiment=upper_recipe): the upper stage on this 2-core machine, one core per run.
# What changes against the paper (Table I) and why:
# - actor/critic [256, 128, 64] instead of [512, 256, 128]: the PPO update is ~70% of the wall
#   time on a CPU; halving the widths doubles env-steps/s (measured: 2.9k -> 5.7k on one core)
# - 400 iterations of 1024 envs x 24 steps (9.8M env steps) instead of 3000 x 4096 x 24
# - the Table II weight ramps keep the paper-scale curve (3000 iterations, conf/stage/upper.yaml):
#   these 400 iterations see its first 13%
env:
  num_envs: 1024
  num_threads: 1
algo:
  actor_hidden: [256, 128, 64]
  critic_hidden: [256, 128, 64]
  torch_threads: 1
iterations: 400
save_every: 10
milestone_every: 100
