# @package _global_
# A fine-tune of the shipped lower policy against a cart-like load (ours): while f* > 0 the
# torso reaction is -(s f* r + m a) along the heading instead of the paper's constant -s f*,
# with a load mass m ~ U(0, 120) kg (the paper's cart is 112.8 kg) and a resistance share
# r ~ U(0.5, 1) (our cart resists 22 N under the paper's f* = 40 N) drawn per cycle, and a the
# pelvis' forward acceleration low-passed over 0.1 s (stage.force.load_*, mdp/force.py). The
# constant reaction taught a lean the cart does not return, and the push fell 1.7-5 s into its
# drive (docs/results.md). Same inputs as pretrained:lower, so init_from starts exactly from it:
#   python -m locomanip.train stage=lower experiment=lower_cart_ft init_from=pretrained:lower run_dir=runs/lower/cart_ft
# and the cart scenarios take it with lower=runs/lower/cart_ft.
defaults:
  - lower_force_fine_ang2
stage:
  # pretrained:lower's force curriculum ended at its 50 N cap: start there, not at 0
  force: {f_max_init_n: 50.0, load_mass_kg: [0.0, 120.0], load_resistance_scale: [0.5, 1.0], load_filter_s: 0.1}
# a fine-tune: the adaptive-KL rate would start at 1e-3, where the shipped run ended at ~1e-4
algo:
  learning_rate: 1.0e-4
