# @package _global_
# Lower-body ablation (Sec. IV-B): no force curriculum; f* ~ U(0, 50 N) from the start.
ablation: no_curriculum
stage:
  force:
    curriculum: false
    sampling: uniform
    f_max_init_n: 50.0
