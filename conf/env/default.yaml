defaults:
  - /schema/env/default@_here_
num_envs: 1024
num_threads: 0
decimation: 4
action_clip: 10.0
nan_actions: reset
