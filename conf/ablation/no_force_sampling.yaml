# @package _global_
# Lower-body ablation (the force-sampling figure): the curriculum without the sampling
# strategy, f* = f_max always.
ablation: no_force_sampling
stage:
  force:
    sampling: max
