# Root config. Every group below is validated by the dataclass schemas in
# locomanip/config/schema.py (a wrong key or type fails at compose time).
defaults:
  - config_schema
  - stage: whole_body
  - ablation: none
  - env: default
  - algo: ppo
  - logger: default
  - override hydra/job_logging: none
  - override hydra/hydra_logging: none
  - _self_

seed: 0
smoke: false

hydra:
  job:
    chdir: false
  run:
    dir: runs/${stage.name}/${now:%Y-%m-%d_%H-%M-%S}${hydra:job.override_dirname}
  sweep:
    dir: runs/${stage.name}/multirun_${now:%Y-%m-%d_%H-%M-%S}
    subdir: ${hydra:job.override_dirname}
  job_logging:
    version: 1
  output_subdir: .hydra
