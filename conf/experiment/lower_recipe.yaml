# @package _global_
# The lower stage as trained here (docs/results.md, "Lower-body stage"): lower_cpu plus three
# measured sample-efficiency options (off in the paper's configuration): the frozen upper
# policy's arm motion and the Table III disturbances ramp in, and a smaller initial action
# noise. Two threads. Resume: resume=runs/lower/ramp_dist (the reference run).
defaults:
  - lower_cpu
env:
  num_threads: 2
algo:
  torch_threads: 2
  init_std: 0.3
stage:
  upper_ramp_iterations: 300
  disturbance_ramp_iterations: 400
