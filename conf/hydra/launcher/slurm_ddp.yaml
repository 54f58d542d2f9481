# One data-parallel training per sweep job on a Slurm cluster, through submitit: each job runs
# nodes x tasks_per_node ranks (one per GPU), which join one process group (locomanip.rl.distributed
# reads the Slurm task ids). `python -m locomanip.train -m hydra/launcher=slurm_ddp
# hydra.launcher.partition=<yours> stage=lower device=cuda env.backend=warp env.num_envs=32768 seed=0,1,2`
defaults:
  - submitit_slurm
  - _self_
timeout_min: 720
nodes: 2
tasks_per_node: 8
gpus_per_node: 8
cpus_per_task: 8
mem_gb: 256
partition: null
submitit_folder: ${hydra.sweep.dir}/.submitit/%j
