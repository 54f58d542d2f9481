# @package _global_
# The force phase of the lower recipe: lower_walk with one f_max for the batch. The lower
# reference run (runs/lower/walk_global) trains with it:
#   python -m locomanip.train stage=lower experiment=lower_force resume=runs/lower/walk_global
# Why (docs/results.md, "The force curriculum moves"): per env, 40 N needs 20 passing cycles in
# every env, at most ~4 % of cycles can pass, and the per-env mean f_max was 0.039 N at 80.6 M env
# steps; globally it climbed 0 -> 10 N in 11 M env steps with locomotion unchanged.
defaults:
  - lower_walk
stage:
  force:
    scope: global
