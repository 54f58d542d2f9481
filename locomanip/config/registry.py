"""The stage registry: each stage module registers itself here when it is imported.

A stage module defines ``Config`` (its typed schema, values in ``conf/stage/<name>.yaml``) and
``build(cfg) -> Task`` (its terms in managers); optionally ``transforms(cfg, base_env)`` (the
TorchRL transforms between its learner and the env, innermost first), ``evaluate(cfg, ckpt,
run_dir, factory)`` (its ``python -m locomanip.eval``; ``factory`` is ``locomanip.factory``, handed
in because it sits above the stages), and ``upgrade_config`` / ``upgrade_state`` for checkpoints written by an older
layout. It ends with ``register(NAME, sys.modules[__name__])``; ``locomanip/stages/__init__.py``
imports every stage module, and ``locomanip.factory`` imports that package before it composes.

The registry lives in the config layer so that the layers below the stages (the env, the
trainer, the checkpoint format) can reach a stage's hooks by name without importing the stages.
"""

from __future__ import annotations

from types import ModuleType

_STAGES: dict[str, ModuleType] = {}


def register(name: str, module: ModuleType) -> None:
    if name in _STAGES and _STAGES[name] is not module:
        raise ValueError(f"stage {name!r} is registered twice ({_STAGES[name].__name__} and {module.__name__})")
    _STAGES[name] = module


def stage_names() -> list[str]:
    return sorted(_STAGES)


def stage_module(name: str) -> ModuleType:
    try:
        return _STAGES[name]
    except KeyError:
        hint = "" if _STAGES else " (no stage is registered yet: import locomanip.stages, as locomanip.factory does)"
        raise ValueError(f"stage={name!r} unknown; allowed: {stage_names()}{hint}") from None


def stage_schemas() -> dict[str, type]:
    """Each registered stage's config schema (defined in its own file, locomanip/stages/)."""
    return {name: m.Config for name, m in _STAGES.items()}


def make_task(stage_cfg):
    return stage_module(stage_cfg.name).build(stage_cfg)


def stage_transforms(cfg, base_env) -> list:
    """The stage's own TorchRL transforms (frozen policies, commands), innermost first."""
    fn = getattr(stage_module(cfg.stage.name), "transforms", None)
    return [] if fn is None else list(fn(cfg, base_env))


def evaluator(name: str):
    """The stage's ``evaluate(cfg, ckpt, run_dir, factory) -> dict``, or None."""
    return getattr(stage_module(name), "evaluate", None)


def upgrade_config(name: str, stage: dict) -> dict:
    fn = getattr(stage_module(name), "upgrade_config", None)
    return stage if fn is None else fn(stage)


def upgrade_state(name: str, task_state: dict) -> dict:
    fn = getattr(stage_module(name), "upgrade_state", None)
    return task_state if fn is None else fn(task_state)
