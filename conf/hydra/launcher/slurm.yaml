# Slurm cluster sweep through submitit:
# `python -m locomanip.train -m hydra/launcher=slurm hydra.launcher.partition=<yours> ...`
defaults:
  - submitit_slurm
  - _self_
timeout_min: 720
nodes: 1
tasks_per_node: 1
cpus_per_task: 16
mem_gb: 32
gpus_per_node: 0
partition: null
submitit_folder: ${hydra.sweep.dir}/.submitit/%j
