# @package _global_
# The delta stage's paper recipe (conf/stage/delta.yaml, Table II unchanged) plus a narrow
# kernel of ours on each hand's world-height error, exp(-e_z^2 / (3 cm)^2), mean over hands.
# Table II's -10 e_z^2 pays 0.004 per step for going from a 2 cm error to none, so the policy
# has almost no slope where the walk's hands already are (the a^h = 0 loop oscillates by
# ~2 cm). Branch runs/delta/fine (from runs/delta/ref at 149) measures it against ref at
# equal env steps (docs/results.md):
#   python -m locomanip.train stage=delta experiment=delta_fine resume=runs/delta/fine
stage:
  rewards:
    hand_height_fine: {func: hand_height_exp, weight: 5.0, params: {std: 0.03}}
