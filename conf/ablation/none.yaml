# @package _global_
# No ablation: the stage's own configuration (for stage=upper, the paper's proposed
# heuristic reward with the optimal sigma schedule).
ablation: none
