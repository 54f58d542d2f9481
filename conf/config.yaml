# Root config. Every group below is validated by the dataclass schemas in
# locomanip/config/schema.py (a wrong key or type fails at compose time).
defaults:
  - config_schema
  - stage: upper
  - ablation: none
  - env: default
  - algo: ppo
  - logger: default
  - optional experiment: null   # e.g. experiment=upper_cpu (conf/experiment/)
  - override hydra/job_logging: none
  - override hydra/hydra_logging: none
  - _self_

seed: 0
smoke: false

hydra:
  job:
    chdir: false
    config:
      override_dirname:
        kv_sep: "-"  # "=" and "," would need quoting when the path is passed back as resume=
        item_sep: "+"
        exclude_keys: [resume, run_dir, logger.wandb.mode, logger.progress]
  run:
    # runs/<stage>/<time>_<overrides>; resume=<run> continues in that run's own folder and
    # run_dir=<path> is used as given; long override lists are shortened (short_name)
    dir: ${run_dir_for:${resume},${run_dir},runs/${stage.name}/${now:%Y-%m-%d_%H-%M-%S}_${short_name:${hydra:job.override_dirname}}}
  sweep:
    dir: runs/${stage.name}/multirun_${now:%Y-%m-%d_%H-%M-%S}
    subdir: ${short_name:${hydra:job.override_dirname}}
  job_logging:
    version: 1
  output_subdir: .hydra
