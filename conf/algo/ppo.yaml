# PPO close to the common G1 recipe (rsl_rl / mjlab): 24 steps per env per iteration,
# 5 epochs, 4 mini-batches, adaptive-KL learning rate with desired KL 0.01: the values are
# the schema's defaults (config/schema.py, PPOConfig).
defaults:
  - /schema/algo/ppo@_here_
