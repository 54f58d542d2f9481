# @package _global_
# upper_precise with the exploration noise capped at half (std 0.05, 0.025 rad per arm joint)
# and the rate halved with it (the KL of a given change of the mean grows as 1/std^2; at 0.1 and
# 1e-4 upper_precise ran at approx_kl 0.04 with 40 % of the samples clipped). A branch of
# runs/upper/precise, compared with it at equal env steps in docs/results.md:
#   python -m locomanip.train stage=upper experiment=upper_precise_std05 resume=runs/upper/precise_std05
defaults:
  - upper_precise
algo:
  max_std: 0.05
  learning_rate: 5.0e-5
  lr_final: 5.0e-5
