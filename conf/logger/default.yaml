# The values are the schema's defaults (config/schema.py, LoggerConfig).
defaults:
  - /schema/logger/default@_here_
