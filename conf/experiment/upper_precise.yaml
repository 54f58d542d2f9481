# @package _global_
# A precision fine-tune of pretrained:upper (ours), for goals that move by a few centimetres
# (the letters scenario). The shipped policy stops at 4.1 cm on the held-out goals, where the
# paper's L1 pose term pays as little per centimetre as at 8 cm, and it explores with
# std 0.28 (0.14 rad per arm joint at action scale 0.5), which the deterministic mean then
# pays for. Two changes, each measured in docs/results.md:
#  - hand_position_exp: sum_i exp(-||d*_i - d_i||^2 / std^2), std 4 cm, weight 1;
#  - algo.max_std 0.1: the exploration noise capped.
# Everything else is smooth_mild's (the shipped run): resume a copy of it, e.g.
#   mkdir -p runs/upper/precise/checkpoints && cp runs/upper/smooth_mild/{config.yaml,metrics.jsonl,train.log} runs/upper/precise/ \
#     && cp runs/upper/smooth_mild/checkpoints/last.pt runs/upper/precise/checkpoints/
#   python -m locomanip.train stage=upper experiment=upper_precise resume=runs/upper/precise
defaults:
  - upper_recipe
stage:
  curriculum:
    action_rate: {mode: step, iterations: 3000, end: -0.01}
    joint_vel: {mode: step, iterations: 3000, end: -5.0e-4}
  rewards:
    hand_position_exp: {weight: 1.0, params: {std: 0.04}}
algo:
  max_std: 0.1
iterations: 8000
