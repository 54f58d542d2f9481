# Parallel local sweep: `python -m locomanip.train -m hydra/launcher=local_parallel ...`
# Each job is its own process (loky); give each job a share of the cores with
# env.num_threads so that jobs do not oversubscribe the machine.
defaults:
  - joblib
  - _self_
n_jobs: 2
backend: loky
