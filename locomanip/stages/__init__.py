"""The stage registry: one line per stage, naming the module that holds it.

A stage module defines ``Config`` (its typed schema, values in ``conf/stage/<name>.yaml``) and
``build(cfg) -> Task`` (its terms in managers); optionally ``transforms(cfg, base_env)`` (the
TorchRL transforms between its learner and the env, innermost first), ``evaluate(cfg, ckpt,
run_dir)`` (its ``python -m locomanip.eval``), and ``upgrade_config`` / ``upgrade_state`` for
checkpoints written by an older layout. Adding a stage is its file, its yaml and its line
here (docs/architecture.md walks through one).
"""

from __future__ import annotations

import importlib
from types import ModuleType

STAGES: dict[str, str] = {
    "whole_body": "locomanip.stages.whole_body",
    "upper": "locomanip.stages.upper",
    "lower": "locomanip.stages.lower",
    "delta": "locomanip.stages.delta",
}


def stage_module(name: str) -> ModuleType:
    try:
        return importlib.import_module(STAGES[name])
    except KeyError:
        raise ValueError(f"stage={name!r} unknown; allowed: {sorted(STAGES)}") from None


def make_task(stage_cfg):
    return stage_module(stage_cfg.name).build(stage_cfg)


def stage_transforms(cfg, base_env) -> list:
    """The stage's own TorchRL transforms (frozen policies, commands), innermost first."""
    fn = getattr(stage_module(cfg.stage.name), "transforms", None)
    return [] if fn is None else list(fn(cfg, base_env))


def evaluator(name: str):
    """The stage's ``evaluate(cfg, ckpt, run_dir) -> dict``, or None."""
    return getattr(stage_module(name), "evaluate", None)


def upgrade_config(name: str, stage: dict) -> dict:
    fn = getattr(stage_module(name), "upgrade_config", None)
    return stage if fn is None else fn(stage)


def upgrade_state(name: str, task_state: dict) -> dict:
    fn = getattr(stage_module(name), "upgrade_state", None)
    return task_state if fn is None else fn(task_state)
