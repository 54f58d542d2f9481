# @package _global_
# upper_precise with moving goals (ours): each goal resampled within an episode moves from the
# last one to the new one over U(0, 4) s (stage.goal_move_s), position linearly and orientation
# by slerp. Alg. 1's goals jump, so a policy trained on them reaches still goals; tracing a
# letter is following a moving one, and upper_precise's hand lagged the goal by about a second
# and sagged 6 cm under it along the T's bar (docs/results.md). A branch of runs/upper/precise:
#   python -m locomanip.train stage=upper experiment=upper_precise_moving resume=runs/upper/precise_moving
defaults:
  - upper_precise
stage:
  goal_move_s: [0.0, 4.0]
