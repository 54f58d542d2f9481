# @package _global_
# The recipe of the shipped pretrained:upper on this 2-core machine (docs/results.md,
# "Upper-body recipe"): the paper's heuristic reward and optimal-sigma schedule (Table IV's
# first row) with the plateau rule that fires, plus the options below, each a named config
# key with its measured effect in docs/results.md's sample-efficiency table.
# Resume a stopped run with resume=runs/upper/<run> (same command otherwise).
env:
  num_envs: 512             # 12k samples per iteration: twice the updates per env step of 1024
  num_threads: 1
algo:
  actor_hidden: [256, 128, 64]
  critic_hidden: [256, 128, 64]
  torch_threads: 1
  # fixed 1e-3 (the KL rule held the rate at 1e-5..3e-4 on 3k-sample mini-batches), then from
  # iteration 1100 a linear anneal over 2000 iterations to 1e-4 with the entropy bonus to 0,
  # so the policy refines under shrinking exploration noise (docs/results.md)
  learning_rate: 1.0e-3
  lr_schedule: decay
  lr_decay_start: 1100
  lr_decay_iterations: 2000
  lr_final: 1.0e-4
  entropy_final: 0.0
  obs_norm_warm_start: rollout   # issue 7 defect 4: statistics from a first rollout
  # init_std 1.0 and entropy 0.005 stay (Table I / rsl_rl): init_std 0.5 with entropy 0.001
  # tracked worse at equal env steps (docs/results.md)
stage:
  # the Table II arrows: the start weights throughout (docs/results.md measures the others)
  curriculum:
    action_rate: {mode: "off"}
    joint_vel: {mode: "off"}
iterations: 6000
save_every: 20
milestone_every: 100
