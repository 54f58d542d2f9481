# The values are the schema's defaults (config/schema.py, EnvConfig).
defaults:
  - /schema/env/default@_here_
