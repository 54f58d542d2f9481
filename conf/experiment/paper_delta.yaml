# @package _global_
# The paper's delta-command recipe and nothing of ours: Table I (4096 envs, 3000 iterations,
# action scale 0.1, [512, 256, 128]), its inputs and rewards, no rest cycles, Alg. 1's
# baseline goals without our self-collision filter. The frozen policies are stage.upper_policy
# and stage.lower_policy: to run the paper end to end, give them the runs of paper_upper and
# paper_lower.
#   python -m locomanip.train stage=delta experiment=paper_delta stage.upper_policy=<run> stage.lower_policy=<run>
env:
  num_envs: 4096
stage:
  velocity: {rest_prob: 0.0}
  workspace:
    collision_free: false
