# @package _global_
# The delta recipe with conditional integration of its height-error integral input (ours):
# stage.target.integral_window_m = 0.05, so each step adds dt x the error only where the hand is
# within 5 cm of its target, and the clip raised 0.1 -> 0.2 m s. Under experiment=delta the
# start's transient (the hands 10-20 cm below their target for the first second) fills the
# integral to its clip before the hands arrive; it then unwinds at the standing error's rate for
# seconds, and in the squat's low phase a steady 2 cm error drives it back to the clip, where it
# stops adding (docs/results.md, "The integral winds up at the start"). The controller applies
# the same window (export metadata height_error_integral_window_m). Branch a trained integral delta:
#   python -m locomanip.train stage=delta experiment=delta_window resume=<run or checkpoint> run_dir=runs/delta/<new>
defaults:
  - delta
  - _self_

stage:
  target:
    integral_window_m: 0.05
    # a 2 cm steady error reaches 0.2 in 10 s; 0.1 stopped seed 10's right hand at 7.5 s of
    # its squat, 0.5 s into the 3 s the gate measures
    integral_clip_ms: 0.2
