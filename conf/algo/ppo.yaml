# PPO close to the common G1 recipe (rsl_rl / mjlab): 24 steps per env per iteration,
# 5 epochs, 4 mini-batches, adaptive-KL learning rate with desired KL 0.01.
defaults:
  - /schema/algo/ppo@_here_
steps_per_env: 24
epochs: 5
minibatches: 4
gamma: 0.99
lam: 0.95
clip_eps: 0.2
value_coef: 1.0
entropy_coef: 0.005
max_grad_norm: 1.0
learning_rate: 1.0e-3
lr_schedule: adaptive
desired_kl: 0.01
init_std: 1.0
actor_hidden: [512, 256, 128]
critic_hidden: [512, 256, 128]
activation: elu
normalize_obs: true
