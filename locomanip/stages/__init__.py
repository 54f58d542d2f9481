"""The stages: importing this package imports every stage module, and each registers itself in
``locomanip.config.registry`` (where its hooks are looked up by name). Adding a stage is its
file, its yaml and its import here (docs/architecture.md walks through one).
"""

from __future__ import annotations

from locomanip.config.registry import (
    evaluator,
    make_task,
    stage_module,
    stage_names,
    stage_schemas,
    stage_transforms,
    upgrade_config,
    upgrade_state,
)
from locomanip.stages import delta, lower, upper, whole_body  # noqa: F401  (each registers itself)

STAGES: tuple[str, ...] = tuple(stage_names())

__all__ = ["STAGES", "evaluator", "make_task", "stage_module", "stage_names", "stage_schemas", "stage_transforms",
           "upgrade_config", "upgrade_state"]
